//! Training over a distribution of settings (`--randomize`), and where each
//! training episode's environment comes from.
use anyhow::bail;
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::setting::Setting;
use crate::task::foraging::Foraging;

/// Ranges the setting is drawn from, uniformly and per episode
/// (`robots=2..10,box-size=0.1..0.4,box-mass=0.5..2`; bounds inclusive).
/// Several such components separated by `|` make a mixture: each episode
/// first picks one component, all equally likely (repeat one to weight it),
/// then draws from its ranges; a setting a component leaves out keeps the
/// base config's value. That balances the episodes toward a hard corner of
/// the range without leaving the rest.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Randomize {
    /// Number of robots.
    pub robots: Option<(usize, usize)>,
    /// Box side (m).
    pub box_size: Option<(f64, f64)>,
    /// Box mass (kg).
    pub box_mass: Option<(f64, f64)>,
    /// The mixture's further components (none: one uniform distribution).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub more: Vec<Randomize>,
}

impl std::str::FromStr for Randomize {
    type Err = anyhow::Error;

    fn from_str(text: &str) -> anyhow::Result<Randomize> {
        let mut parts = text.split('|');
        let mut first = parse_component(parts.next().unwrap_or(""))?;
        for p in parts {
            first.more.push(parse_component(p)?);
        }
        Ok(first)
    }
}

/// One component of `--randomize` (no `|`).
fn parse_component(text: &str) -> anyhow::Result<Randomize> {
    if text.trim().is_empty() {
        bail!("--randomize: an empty component (expected KEY=LOW..HIGH, … between `|`)");
    }
    let mut r = Randomize::default();
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (key, range) = part
            .split_once('=')
            .ok_or_else(|| anyhow::anyhow!("--randomize `{part}`: expected KEY=LOW..HIGH"))?;
        let (lo, hi) = range
            .split_once("..")
            .ok_or_else(|| anyhow::anyhow!("--randomize `{part}`: expected a range LOW..HIGH"))?;
        let num = |v: &str| -> anyhow::Result<f64> {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| anyhow::anyhow!("--randomize `{part}`: `{v}` is not a number"))
        };
        let (a, b) = (num(lo)?, num(hi)?);
        if a > b || a <= 0.0 {
            bail!("--randomize `{part}`: expected 0 < LOW ≤ HIGH");
        }
        let unknown = || {
            anyhow::anyhow!(
                "--randomize: unknown key `{}` (expected robots, box-size, box-mass)",
                key.trim()
            )
        };
        match key.parse::<Setting>().map_err(|_| unknown())? {
            Setting::Robots => {
                if a.fract() != 0.0 || b.fract() != 0.0 {
                    bail!("--randomize `{part}`: robot counts are whole numbers");
                }
                r.robots = Some((a as usize, b as usize));
            }
            Setting::BoxSize => r.box_size = Some((a, b)),
            Setting::BoxMass => r.box_mass = Some((a, b)),
            Setting::Boxes | Setting::Steps => return Err(unknown()),
        }
    }
    Ok(r)
}

impl Randomize {
    /// The mixture's components, the first being `self`'s own ranges.
    fn components(&self) -> impl Iterator<Item = &Randomize> {
        std::iter::once(self).chain(&self.more)
    }

    /// The setting of the episode with this seed (a stream of its own, so the
    /// episode's placement and noise are unaffected).
    pub fn sample(&self, base: &Config, seed: u64) -> Config {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_0F5E_7714_6500);
        // Without a mixture no draw is spent on the pick, so a one-component
        // run draws exactly as before mixtures existed.
        let comp = if self.more.is_empty() {
            self
        } else {
            match rng.random_range(0..=self.more.len()) {
                0 => self,
                k => &self.more[k - 1],
            }
        };
        let mut c = base.clone();
        if let Some((a, b)) = comp.robots {
            c.swarm.robots = rng.random_range(a..=b);
        }
        if let Some((a, b)) = comp.box_size {
            c.world.boxes.size = rng.random_range(a..=b);
        }
        if let Some((a, b)) = comp.box_mass {
            c.world.boxes.mass = rng.random_range(a..=b);
        }
        c
    }

    /// Check every setting at the corners of every component's ranges is a
    /// valid config.
    pub fn validate(&self, base: &Config) -> anyhow::Result<()> {
        self.components()
            .try_for_each(|c| c.validate_component(base))
    }

    fn validate_component(&self, base: &Config) -> anyhow::Result<()> {
        for pick in 0..8u32 {
            let mut c = base.clone();
            let corner = |(a, b): (f64, f64), bit: u32| if pick >> bit & 1 == 1 { b } else { a };
            if let Some((a, b)) = self.robots {
                c.swarm.robots = corner((a as f64, b as f64), 0) as usize;
            }
            if let Some(r) = self.box_size {
                c.world.boxes.size = corner(r, 1);
            }
            if let Some(r) = self.box_mass {
                c.world.boxes.mass = corner(r, 2);
            }
            c.validate()
                .map_err(|e| anyhow::anyhow!("--randomize leads to an invalid setting: {e}"))?;
        }
        Ok(())
    }
}

/// Where an episode's environment comes from.
pub enum EnvSource {
    /// One setting: a prepared environment, cloned per episode.
    Fixed(Box<Foraging>),
    /// A setting drawn per episode from its seed.
    Randomized(Box<Config>, Randomize),
}

impl EnvSource {
    /// The environments of `cfg`, or of a distribution around it.
    pub fn new(cfg: &Config, randomize: Option<&Randomize>) -> anyhow::Result<EnvSource> {
        Ok(match randomize {
            None => EnvSource::Fixed(Box::new(Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)?)),
            Some(r) => {
                r.validate(cfg)?;
                EnvSource::Randomized(Box::new(cfg.clone()), r.clone())
            }
        })
    }

    /// The environment for the episode with this seed.
    pub fn env(&self, seed: u64) -> Foraging {
        match self {
            EnvSource::Fixed(t) => (**t).clone(),
            EnvSource::Randomized(base, r) => {
                let c = r.sample(base, seed);
                Foraging::new(&c.world, &c.swarm, &c.task)
                    .expect("the base config's rule base loaded when the run started")
            }
        }
    }
}
