//! Print the foraging scenario's observation terms as a markdown table (for
//! docs/TRACE.md and docs/DESIGN-DECISIONS.md):
//! `cargo run -p forage-env --example observation_table`.
fn main() {
    print!("{}", forage_env::task::foraging::observation_markdown());
}
