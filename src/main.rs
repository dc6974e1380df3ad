use clap::Parser;

fn main() {
    // Die quietly on a closed pipe (`forage eval | head`) like other Unix tools,
    // instead of panicking in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default disposition of SIGPIPE before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = forage::cli::Cli::parse();
    forage::progress::init_logging(cli.quiet, cli.verbose);
    if let Err(e) = forage::cli::run(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
