//! Running many episodes on a thread pool of a chosen size, with a progress bar
//! on stderr: what every command that evaluates shares.
/// Run `f` on a rayon pool of `threads` threads (0 = all cores).
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> anyhow::Result<T> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    Ok(pool.install(f))
}

/// How much forage tells on stderr, from the global `-q` / `-v` flags: `-q`
/// only warnings (no bars, no progress lines), default also progress and notes
/// (info), `-v` debug, `-vv` trace. Errors are printed by `main` whatever the
/// level. Set once, before any command runs.
pub fn init_logging(quiet: bool, verbose: u8) {
    use tracing_subscriber::filter::LevelFilter;
    let level = match (quiet, verbose) {
        (true, _) => LevelFilter::WARN,
        (false, 0) => LevelFilter::INFO,
        (false, 1) => LevelFilter::DEBUG,
        (false, _) => LevelFilter::TRACE,
    };
    // Plain lines (no time, level or module): they go to logs of nohup or
    // SLURM, where the message is what counts. `try_init`: a second call (tests
    // running commands in one process) keeps the first subscriber.
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_max_level(level)
        .without_time()
        .with_target(false)
        .with_level(false)
        .try_init();
}

/// A progress bar with elapsed time and ETA on stderr (hidden when not a
/// terminal, and with `-q`).
pub fn progress(len: u64, what: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new(len);
    if !tracing::enabled!(tracing::Level::INFO) {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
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

/// The progress of a long run (training): a bar on a terminal; where stderr
/// is not a terminal (nohup, SLURM, a pipe), where the bar is hidden, one plain
/// line on stderr every `every` steps and at the last step instead, e.g.
/// `train 20/600: session 1/10: reward mean … (37 s elapsed)`. `-q` hides both.
pub struct RunProgress {
    bar: indicatif::ProgressBar,
    plain: bool,
    every: u64,
    len: u64,
    what: String,
    t0: std::time::Instant,
}

impl RunProgress {
    /// A run of `len` steps named `what`; plain lines every `every` steps (0: only the last).
    pub fn new(len: u64, what: &str, every: u64) -> RunProgress {
        use std::io::IsTerminal;
        RunProgress {
            bar: progress(len, what),
            plain: !std::io::stderr().is_terminal(),
            every,
            len,
            what: what.to_string(),
            t0: std::time::Instant::now(),
        }
    }

    /// The same, drawing and printing nothing (an MPI rank other than the root).
    pub fn silent(mut self) -> RunProgress {
        self.bar
            .set_draw_target(indicatif::ProgressDrawTarget::hidden());
        self.plain = false;
        self
    }

    /// `pos` steps of `len` done; `msg` says how it goes.
    pub fn set(&self, pos: u64, msg: String) {
        if self.plain && ((self.every > 0 && pos.is_multiple_of(self.every)) || pos == self.len) {
            tracing::info!(
                "{} {pos}/{}: {msg} ({:.0} s elapsed)",
                self.what,
                self.len,
                self.t0.elapsed().as_secs_f64()
            );
        }
        self.bar.set_position(pos);
        self.bar.set_message(msg);
    }

    /// Remove the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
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
                        crate::files::write_atomic(&p, t.to_csv(i).as_bytes())?;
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
