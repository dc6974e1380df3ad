//! Training over a distribution of settings (`--randomize`), and where each
//! training episode's environment comes from.
use anyhow::bail;
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::setting::Setting;
use crate::task::foraging::Foraging;

/// Ranges the setting is drawn from, uniformly and per episode
/// (`robots=2..10,box-size=0.1..0.4,box-mass=0.5..2`; bounds inclusive).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Randomize {
    /// Number of robots.
    pub robots: Option<(usize, usize)>,
    /// Box side (m).
    pub box_size: Option<(f64, f64)>,
    /// Box mass (kg).
    pub box_mass: Option<(f64, f64)>,
}

impl std::str::FromStr for Randomize {
    type Err = anyhow::Error;

    fn from_str(text: &str) -> anyhow::Result<Randomize> {
        let mut r = Randomize::default();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (key, range) = part
                .split_once('=')
                .ok_or_else(|| anyhow::anyhow!("--randomize `{part}`: expected KEY=LOW..HIGH"))?;
            let (lo, hi) = range.split_once("..").ok_or_else(|| {
                anyhow::anyhow!("--randomize `{part}`: expected a range LOW..HIGH")
            })?;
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
}

impl Randomize {
    /// The setting of the episode with this seed (a stream of its own, so the
    /// episode's placement and noise are unaffected).
    pub fn sample(&self, base: &Config, seed: u64) -> Config {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_0F5E_7714_6500);
        let mut c = base.clone();
        if let Some((a, b)) = self.robots {
            c.swarm.robots = rng.random_range(a..=b);
        }
        if let Some((a, b)) = self.box_size {
            c.world.boxes.size = rng.random_range(a..=b);
        }
        if let Some((a, b)) = self.box_mass {
            c.world.boxes.mass = rng.random_range(a..=b);
        }
        c
    }

    /// Check every setting at the range's corners is a valid config.
    pub fn validate(&self, base: &Config) -> anyhow::Result<()> {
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
