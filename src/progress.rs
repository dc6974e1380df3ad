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
/// unless `quiet`; results in seed order. With `trace_dir`, every episode's
/// trace is also written there as `episode_NNNN.csv` (docs/TRACE.md), chunk
/// by chunk, so memory stays bounded.
pub fn run_episodes<D>(
    env: &crate::task::Foraging,
    driver: &D,
    seeds: &[u64],
    threads: usize,
    what: &str,
    quiet: bool,
    trace_dir: Option<&std::path::Path>,
) -> anyhow::Result<Vec<crate::task::EpisodeStats>>
where
    D: crate::driver::Driver + Clone + Send + Sync,
{
    use anyhow::Context;
    if let Some(d) = trace_dir {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
    }
    let pb = progress(seeds.len() as u64, what);
    if quiet {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let stats = with_threads(threads, || -> anyhow::Result<Vec<_>> {
        // Chunks of a few episodes per core keep the bar moving without changing results.
        let chunk = 4 * rayon::current_num_threads().max(1);
        let mut all = Vec::with_capacity(seeds.len());
        for (ci, c) in seeds.chunks(chunk).enumerate() {
            match trace_dir {
                None => all.extend(crate::episode::run_many(env, driver, c)),
                Some(d) => {
                    for (j, (s, t)) in crate::episode::run_many_traced(env, driver, c)
                        .into_iter()
                        .enumerate()
                    {
                        let i = ci * chunk + j;
                        let p = trace_path(d, i);
                        crate::policy::write_atomic(&p, t.to_csv(i).as_bytes())
                            .with_context(|| format!("writing {}", p.display()))?;
                        all.push(s);
                    }
                }
            }
            pb.inc(c.len() as u64);
        }
        Ok(all)
    })??;
    pb.finish_and_clear();
    Ok(stats)
}

/// The trace file of episode `i` in `dir`.
pub fn trace_path(dir: &std::path::Path, i: usize) -> std::path::PathBuf {
    dir.join(format!("episode_{i:04}.csv"))
}
