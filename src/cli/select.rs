//! `forage select`: ship the winner of a multi-session run whose sessions ran
//! as separate jobs (`forage train --session K`).
use std::path::PathBuf;

use clap::Args;

use crate::progress::with_threads;
use crate::train::sessions::select_sessions;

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
    let outcome = with_threads(a.threads, || select_sessions(&a.run_dir))??;
    let episodes =
        crate::train::cmaes::read_options(&crate::train::sessions::session_dir(&a.run_dir, 1))?
            .final_episodes;
    println!("run folder      {}", a.run_dir.display());
    super::train::print_outcome(&a.run_dir, &outcome, episodes);
    println!("selection       {:.1} s wall", t0.elapsed().as_secs_f64());
    println!(
        "evaluate with   forage eval --policy {}",
        a.run_dir.join("best.json").display()
    );
    Ok(())
}
