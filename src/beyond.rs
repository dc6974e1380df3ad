//! The cells beyond the paper's Tables 2–4 (issue #33): larger swarms, heavier
//! and odd-sized boxes, the tables' corners combined, several boxes, more
//! noise. Each cell is a config, stated once here; `forage beyond` runs any
//! drivers over all of them on the same held-out seeds.
use std::fmt::Write as _;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::episode::{run_many, Summary};
use crate::sweep::{row_seeds, AnyDriver};
use crate::task::foraging::Foraging;

/// One cell: a name, and how its config differs from the paper's.
#[derive(Clone, Copy, Debug)]
pub struct Cell {
    /// Short name, as the table prints it.
    pub name: &'static str,
    /// What it changes, in words.
    pub what: &'static str,
    /// The config, from the paper's defaults.
    pub make: fn() -> anyhow::Result<Config>,
}

/// The paper's setting with `f` applied.
fn paper(f: impl FnOnce(&mut Config)) -> anyhow::Result<Config> {
    let mut c = Config::default();
    f(&mut c);
    c.validate()?;
    Ok(c)
}

/// A scale preset (configs/scale/robots-N.toml).
fn preset(n: usize) -> anyhow::Result<Config> {
    Ok(forage_env::presets::scale(n)?)
}

/// Every cell, in table order.
pub const CELLS: [Cell; 11] = [
    Cell {
        name: "15 robots",
        what: "15 robots in the paper's 5 × 5 m arena, the U in rows (rows = 0)",
        make: || {
            paper(|c| {
                c.swarm.robots = 15;
                c.swarm.formation.rows = 0;
            })
        },
    },
    Cell {
        name: "20 robots",
        what: "configs/scale/robots-20.toml (7 × 7 m, 0.5 m 2.5 kg box)",
        make: || preset(20),
    },
    Cell {
        name: "50 robots",
        what: "configs/scale/robots-50.toml (11 × 11 m, 0.8 m 4 kg box)",
        make: || preset(50),
    },
    Cell {
        name: "100 robots",
        what: "configs/scale/robots-100.toml (16 × 16 m, 1.15 m 5.75 kg box)",
        make: || preset(100),
    },
    Cell {
        name: "3 kg, 3 robots",
        what: "a 3 kg box: 7.4 N of floor friction, more than one robot's 5.7 N",
        make: || paper(|c| c.world.boxes.mass = 3.0),
    },
    Cell {
        name: "2 robots, 2 kg, 40 cm",
        what: "Tables 2–4's corners combined",
        make: || {
            paper(|c| {
                c.swarm.robots = 2;
                c.world.boxes.mass = 2.0;
                c.world.boxes.size = 0.4;
            })
        },
    },
    Cell {
        name: "10 robots, 2 kg, 10 cm",
        what: "Tables 2–4's corners combined",
        make: || {
            paper(|c| {
                c.swarm.robots = 10;
                c.world.boxes.mass = 2.0;
                c.world.boxes.size = 0.1;
            })
        },
    },
    Cell {
        name: "2 robots, 10 cm",
        what: "Tables 3–4's corners combined",
        make: || {
            paper(|c| {
                c.swarm.robots = 2;
                c.world.boxes.size = 0.1;
            })
        },
    },
    Cell {
        name: "50 cm box",
        what: "a box past Table 3's largest (40 cm)",
        make: || paper(|c| c.world.boxes.size = 0.5),
    },
    Cell {
        name: "3 boxes",
        what: "three boxes in a row (Figure 8), 2,100 macro steps",
        make: || {
            paper(|c| {
                c.task.boxes = 3;
                c.task.max_steps = 2100;
            })
        },
    },
    Cell {
        name: "2× noise",
        what: "the LiDAR's and the wheels' noise doubled",
        make: || {
            paper(|c| {
                let n = &mut c.world.noise;
                n.lidar.sigma_hit *= 2.0;
                n.lidar.sigma_hit_rel *= 2.0;
                n.actuator.wheel_bias_std *= 2.0;
                n.actuator.wheel_noise_std *= 2.0;
            })
        },
    },
];

/// One driver's result in one cell.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct CellResult {
    /// The cell's name.
    pub cell: String,
    /// The driver (a policy's file name, or "scripted baseline").
    pub driver: String,
    /// Robots in the cell.
    pub robots: usize,
    /// Engine the episodes ran on.
    pub engine: String,
    /// The figures (the same keys as `eval --json`'s summary).
    #[serde(flatten)]
    pub summary: Summary,
}

/// Episodes a cell runs: `large` for swarms of 50 robots or more (an episode
/// of theirs costs 25–100 of the paper's), else `episodes`.
pub fn episodes_for(robots: usize, episodes: usize, large: usize) -> usize {
    if robots >= 50 {
        large
    } else {
        episodes
    }
}

/// Run every driver over every cell on `engine` (None: each cell's own),
/// cell k on the held-out seeds of sweep row k; `on_done(n)` after every n
/// episodes.
pub fn run_cells(
    drivers: &[(String, AnyDriver)],
    engine: Option<forage_sim::PhysicsEngine>,
    episodes: usize,
    large: usize,
    seed: u64,
    on_done: &(dyn Fn(u64) + Sync),
) -> anyhow::Result<Vec<CellResult>> {
    let cfgs: Vec<Config> = CELLS
        .iter()
        .map(|c| {
            let mut cfg = (c.make)().with_context(|| format!("cell `{}`", c.name))?;
            if let Some(e) = engine {
                cfg.world.physics.engine = e;
            }
            Ok(cfg)
        })
        .collect::<anyhow::Result<_>>()?;
    let mut out = Vec::new();
    let chunk = 4 * rayon::current_num_threads().max(1);
    for (row, (cell, cfg)) in CELLS.iter().zip(&cfgs).enumerate() {
        let n = episodes_for(cfg.swarm.robots, episodes, large);
        let seeds = row_seeds(seed, row, n);
        for (name, driver) in drivers {
            // Each driver over its own lower layer: an end-to-end policy's
            // robots run its network, the occlusion rule's their own slots,
            // every other driver's the cell's rules and the U.
            let cfg = driver.layer_of(cfg);
            driver.check_layer(&cfg, name)?;
            let env = Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)?;
            let mut stats = Vec::with_capacity(n);
            for c in seeds.chunks(chunk) {
                stats.extend(run_many(&env, driver, c));
                on_done(c.len() as u64);
            }
            out.push(CellResult {
                cell: cell.name.to_string(),
                driver: name.clone(),
                robots: cfg.swarm.robots,
                engine: format!("{:?}", cfg.world.physics.engine).to_lowercase(),
                summary: Summary::of(&stats),
            });
        }
    }
    Ok(out)
}

/// Total episodes [`run_cells`] runs for `drivers` drivers.
pub fn total_episodes(drivers: usize, episodes: usize, large: usize) -> anyhow::Result<u64> {
    let mut total = 0;
    for c in &CELLS {
        let robots = (c.make)()?.swarm.robots;
        total += (drivers * episodes_for(robots, episodes, large)) as u64;
    }
    Ok(total)
}

/// The results as a Markdown table: one row per cell, one column per driver
/// (success with its 95 % Wilson interval, and the episodes).
pub fn markdown_table(results: &[CellResult]) -> String {
    let mut drivers: Vec<&str> = Vec::new();
    for r in results {
        if !drivers.contains(&r.driver.as_str()) {
            drivers.push(&r.driver);
        }
    }
    let mut s = String::from("| cell | episodes |");
    for d in &drivers {
        let _ = write!(s, " {d}: success (95 % CI) |");
    }
    s.push_str("\n|---|---:|");
    s.push_str(&"---:|".repeat(drivers.len()));
    s.push('\n');
    for cell in &CELLS {
        let row: Vec<&CellResult> = results.iter().filter(|r| r.cell == cell.name).collect();
        let Some(first) = row.first() else { continue };
        let _ = write!(s, "| {} | {} |", cell.name, first.summary.episodes);
        for d in &drivers {
            match row.iter().find(|r| r.driver == *d) {
                Some(r) => {
                    let sm = &r.summary;
                    let ci = sm.success_ci95.map_or(String::new(), |[lo, hi]| {
                        format!(" ({:.0}–{:.0})", 100.0 * lo, 100.0 * hi)
                    });
                    let _ = write!(s, " {:.0} %{ci} |", 100.0 * sm.success_rate);
                }
                None => s.push_str(" — |"),
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_cell_is_a_valid_config_and_differs_from_the_paper() {
        let paper = Config::default();
        for c in &CELLS {
            let cfg = (c.make)().unwrap();
            assert_ne!(cfg, paper, "{}", c.name);
        }
        let names: std::collections::BTreeSet<_> = CELLS.iter().map(|c| c.name).collect();
        assert_eq!(names.len(), CELLS.len(), "cell names are unique");
    }

    #[test]
    fn a_table_has_a_column_per_driver_and_a_row_per_cell_run() {
        let r = |cell: &str, driver: &str, k: usize| CellResult {
            cell: cell.into(),
            driver: driver.into(),
            robots: 3,
            engine: "fast".into(),
            summary: Summary {
                episodes: 10,
                successes: k,
                success_rate: k as f64 / 10.0,
                success_ci95: forage_env::episode::wilson95(k, 10),
                ..Summary::default()
            },
        };
        let t = markdown_table(&[
            r("3 boxes", "a", 9),
            r("3 boxes", "b", 5),
            r("2× noise", "a", 10),
        ]);
        assert!(
            t.contains("| a: success (95 % CI) | b: success (95 % CI) |"),
            "{t}"
        );
        assert!(
            t.contains("| 3 boxes | 10 | 90 % (60–98) | 50 % (24–76) |"),
            "{t}"
        );
        assert!(t.contains("| 2× noise | 10 | 100 % (72–100) | — |"), "{t}");
    }
}
