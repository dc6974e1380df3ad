use clap::Parser;

fn main() {
    let cli = forage::cli::Cli::parse();
    if let Err(e) = forage::cli::run(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
