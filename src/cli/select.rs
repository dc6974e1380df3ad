//! `forage select`: ship the winner of a multi-session run whose sessions ran
//! as separate jobs (`forage train --session K`).
use std::path::PathBuf;

use clap::Args;

use crate::progress::with_threads;
use crate::render::training::Charts;
use crate::train::sessions::select_sessions;
use crate::train::team::with_team;

/// Arguments of `forage select`.
#[derive(Args, Debug)]
pub struct SelectArgs {
    /// The run folder (the --out of `forage train --session K`), holding session-1/ ... session-N/.
    pub run_dir: PathBuf,
    /// Worker threads (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// Run `forage select`.
pub fn run(a: SelectArgs) -> anyhow::Result<()> {
    let t0 = std::time::Instant::now();
    with_team(|team| {
        let outcome = with_threads(a.threads, || {
            select_sessions(team, &a.run_dir, &mut Charts(|_, _: &_, _| {}))
        })??;
        if team.is_root() {
            print(&a, &outcome, t0)?;
        }
        Ok(())
    })
}

/// What `forage select` prints (rank 0).
fn print(
    a: &SelectArgs,
    outcome: &crate::train::sessions::SessionsOutcome,
    t0: std::time::Instant,
) -> anyhow::Result<()> {
    let episodes = crate::train::read_options(&crate::train::sessions::session_dir(&a.run_dir, 1))?
        .final_episodes;
    println!("run folder      {}", a.run_dir.display());
    super::train::print_outcome(&a.run_dir, outcome, episodes);
    println!("selection       {:.1} s wall", t0.elapsed().as_secs_f64());
    println!(
        "evaluate with   forage eval --policy {}",
        a.run_dir.join("best.json").display()
    );
    Ok(())
}
