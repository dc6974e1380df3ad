//! Running many episodes on a thread pool of a chosen size, with a progress bar
//! on stderr: what every command that evaluates shares.
/// Run `f` on a rayon pool of `threads` threads (0 = all cores).
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> anyhow::Result<T> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    Ok(pool.install(f))
}

/// A progress bar with elapsed time and ETA on stderr (hidden when not a terminal).
pub fn progress(len: u64, what: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new(len);
    pb.set_style(
        indicatif::ProgressStyle::with_template(
            "{prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed} elapsed, ETA {eta})",
        )
        .expect("static template")
        .progress_chars("=> "),
    );
    pb.set_prefix(what.to_string());
    pb
}

/// Episodes of `driver` for `seeds` on `threads` threads, with a progress bar
/// unless `quiet`; results in seed order.
pub fn run_episodes<D>(
    env: &crate::task::Foraging,
    driver: &D,
    seeds: &[u64],
    threads: usize,
    what: &str,
    quiet: bool,
) -> anyhow::Result<Vec<crate::task::EpisodeStats>>
where
    D: crate::driver::Driver + Clone + Send + Sync,
{
    let pb = progress(seeds.len() as u64, what);
    if quiet {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    // Chunks of a few episodes per core keep the bar moving without changing results.
    let chunk = 4 * rayon::current_num_threads().max(1);
    let stats = with_threads(threads, || {
        seeds
            .chunks(chunk)
            .flat_map(|c| {
                let r = crate::episode::run_many(env, driver, c);
                pb.inc(c.len() as u64);
                r
            })
            .collect::<Vec<_>>()
    })?;
    pb.finish_and_clear();
    Ok(stats)
}
