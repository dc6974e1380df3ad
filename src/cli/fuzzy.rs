//! `forage fuzzy`: evaluate a rule base on CSV rows, or draw its membership functions.
use anyhow::{anyhow, bail, Context, Result};
use clap::{Args, Subcommand};
use forage_fuzzy::Engine;
use std::io::{BufRead, BufWriter, Write};
use std::path::PathBuf;

/// Arguments of `forage fuzzy`.
#[derive(Args, Debug)]
pub struct FuzzyArgs {
    /// What to do with the rule base.
    #[command(subcommand)]
    pub command: FuzzyCommand,
}

/// The `forage fuzzy` subcommands.
#[derive(Subcommand, Debug)]
pub enum FuzzyCommand {
    /// Read CSV input rows from stdin (header = input variable names, any order) and write
    /// the inputs and outputs as CSV to stdout.
    Eval(EvalArgs),
    /// Draw every variable's terms (the paper's Figure 1), one PNG per variable.
    Plot(PlotArgs),
    /// Tune a rule base's vertices and consequents (every order among them kept)
    /// for a frozen formation policy, by the default evolution strategy
    /// (sep-CMA-ES); writes best.fll into --out (docs/TRANSFER.md).
    Tune(Box<TuneArgs>),
}

/// Arguments of `forage fuzzy tune`.
#[derive(Args, Debug)]
pub struct TuneArgs {
    /// The scenario (its --rules is the rule base to start from; default rules/paper.fll).
    #[command(flatten)]
    pub setting: crate::cli::common::SettingArgs,
    /// The frozen formation policy that drives the U.
    #[arg(long, default_value = crate::driver::PAPER_POLICY_PATH)]
    pub policy: PathBuf,
    /// Run folder.
    #[arg(long, default_value = "runs/tune")]
    pub out: PathBuf,
    /// Generations at most.
    #[arg(long, default_value_t = 200)]
    pub iterations: usize,
    /// Also stop once this many macro steps are simulated (0: no budget).
    #[arg(long, default_value_t = 0)]
    pub max_sim_steps: u64,
    /// Candidates a generation.
    #[arg(long, default_value_t = 8)]
    pub popsize: usize,
    /// Initial step size, as a fraction of each variable's range.
    #[arg(long, default_value_t = 0.02)]
    pub sigma0: f64,
    /// Episodes each candidate is scored on (the same for all of a generation).
    #[arg(long, default_value_t = 3)]
    pub episodes: usize,
    /// Validate the mean every this many generations (and at the last).
    #[arg(long, default_value_t = 10)]
    pub validate_every: usize,
    /// Episodes of a validation.
    #[arg(long, default_value_t = 24)]
    pub validate_episodes: usize,
    /// Return points a second of contact costs (robot–robot pair-seconds plus
    /// robot–wall robot-seconds) in the fitness and the validation's return:
    /// a tuner that prices touching (0: success and return alone).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub contact_cost: f64,
    /// Seed of the strategy and the episodes.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Continue the run in --out (the same options; --iterations and --max-sim-steps may grow).
    #[arg(long)]
    pub resume: bool,
    /// Worker threads (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// Arguments of `forage fuzzy eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// The rule base (FLL).
    #[arg(long)]
    pub rules: PathBuf,
    /// Add each rule's firing strength (weight × antecedent) as columns rule1..ruleN; the
    /// rules' texts go to stderr.
    #[arg(long)]
    pub explain: bool,
    /// Also reject inputs outside their variable's range instead of evaluating them.
    #[arg(long)]
    pub strict: bool,
    /// Evaluate NaN and infinite inputs as fuzzylite does (no rule fires on
    /// them, so an output silently takes its default) instead of rejecting the
    /// row: for conformance work against fuzzylite. Not with --strict.
    #[arg(long, conflicts_with = "strict")]
    pub allow_nan: bool,
}

/// Arguments of `forage fuzzy plot`.
#[derive(Args, Debug)]
pub struct PlotArgs {
    /// The rule base (FLL).
    #[arg(long)]
    pub rules: PathBuf,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Picture width in pixels.
    #[arg(long, default_value_t = 900)]
    pub width: u32,
    /// Picture height in pixels.
    #[arg(long, default_value_t = 450)]
    pub height: u32,
}

/// Run `forage fuzzy`.
pub fn run(a: FuzzyArgs) -> Result<()> {
    match a.command {
        FuzzyCommand::Eval(a) => {
            let engine = forage_fuzzy::load_ready_engine(&a.rules)?;
            if a.explain {
                for k in 0..engine.n_rules() {
                    eprintln!("rule{}: {}", k + 1, engine.rule_text(k).unwrap_or_default());
                }
            }
            let stdin = std::io::stdin();
            let stdout = std::io::stdout();
            let mut out = BufWriter::new(stdout.lock());
            let opts = CsvOptions {
                explain: a.explain,
                strict: a.strict,
                allow_nan: a.allow_nan,
            };
            eval_csv(&engine, stdin.lock(), &mut out, &opts)?;
            out.flush()?;
            Ok(())
        }
        FuzzyCommand::Tune(a) => tune(*a),
        FuzzyCommand::Plot(a) => {
            let engine = forage_fuzzy::load_engine(&a.rules)?;
            let files = crate::render::membership::plot_engine(&engine, &a.out, a.width, a.height)?;
            for f in files {
                println!("{}", f.display());
            }
            Ok(())
        }
    }
}

/// Run `forage fuzzy tune`.
fn tune(a: TuneArgs) -> Result<()> {
    use crate::train::tune::{tune, TuneOptions};
    let cfg = a.setting.training_config()?;
    let opts = TuneOptions {
        policy: a.policy.display().to_string(),
        seed: a.seed,
        popsize: a.popsize,
        sigma0: a.sigma0,
        episodes: a.episodes,
        iterations: a.iterations,
        max_sim_steps: a.max_sim_steps,
        validate_every: a.validate_every,
        validate_episodes: a.validate_episodes,
        contact_cost: a.contact_cost,
    };
    let len = if a.max_sim_steps > 0 {
        a.max_sim_steps
    } else {
        a.iterations as u64
    };
    let pb = crate::progress::RunProgress::new(len, "fuzzy tune", 0);
    let (mut steps, t0) = (0u64, std::time::Instant::now());
    let log = crate::progress::with_threads(a.threads, || {
        tune(&cfg, &opts, &a.out, a.resume, &mut |row| {
            steps += row.sim_steps;
            let pos = if a.max_sim_steps > 0 {
                steps
            } else {
                row.iteration as u64
            };
            pb.set(
                pos,
                format!(
                    "return {:.1}, validation success {}",
                    row.mean_reward,
                    if row.val_success.is_nan() {
                        "-".into()
                    } else {
                        format!("{:.0} %", 100.0 * row.val_success)
                    }
                ),
            );
        })
    })??;
    pb.finish();
    let best = log.iter().rev().find(|r| !r.val_success.is_nan());
    println!("run folder      {}", a.out.display());
    println!("generations     {}", log.len());
    println!(
        "macro steps     {}",
        log.iter().map(|r| r.sim_steps).sum::<u64>()
    );
    if let Some(b) = best {
        println!(
            "best validation success {:.1} %, return {:.1}",
            100.0 * b.val_success,
            b.val_return
        );
    }
    println!("this session    {:.1} s wall", t0.elapsed().as_secs_f64());
    println!(
        "evaluate with   forage eval --policy {} --rules {}",
        a.policy.display(),
        a.out.join("best.fll").display()
    );
    Ok(())
}

/// Split a CSV line into trimmed fields (no quoting: names and numbers need none).
fn fields(line: &str) -> Vec<&str> {
    line.split(',').map(str::trim).collect()
}

/// How [`eval_csv`] treats its rows.
#[derive(Clone, Copy, Debug, Default)]
pub struct CsvOptions {
    /// Add each rule's firing strength as columns rule1..ruleN.
    pub explain: bool,
    /// Reject inputs outside their variable's range ([`Engine::process_strict`]).
    pub strict: bool,
    /// Evaluate NaN and infinite inputs (fuzzylite's behaviour) instead of rejecting them.
    pub allow_nan: bool,
}

/// Evaluate every CSV row of `input` and write the result CSV to `out`. Errors name the
/// row (1 = first data row), its line and the column.
pub fn eval_csv(
    engine: &Engine,
    input: impl BufRead,
    mut out: impl Write,
    opts: &CsvOptions,
) -> Result<()> {
    let &CsvOptions {
        explain,
        strict,
        allow_nan,
    } = opts;
    let mut lines = input.lines().enumerate();
    let header = loop {
        match lines.next() {
            Some((_, l)) => {
                let l = l.context("reading the CSV header")?;
                if !l.trim().is_empty() {
                    break l;
                }
            }
            None => bail!("empty input: expected a CSV header naming the input variables"),
        }
    };
    let names = fields(&header);
    let mut col_of_input = vec![usize::MAX; engine.n_inputs()];
    for (c, name) in names.iter().enumerate() {
        let Some(i) = engine.input_index(name) else {
            let all: Vec<&str> = engine.inputs().iter().map(|v| v.name()).collect();
            bail!(
                "header, column {}: '{name}' is not an input variable (expected: {})",
                c + 1,
                all.join(", ")
            );
        };
        if col_of_input[i] != usize::MAX {
            bail!("header, column {}: '{name}' appears twice", c + 1);
        }
        col_of_input[i] = c;
    }
    if let Some(i) = col_of_input.iter().position(|&c| c == usize::MAX) {
        bail!(
            "header: no column for input variable '{}'",
            engine.inputs()[i].name()
        );
    }
    let mut head: Vec<String> = names.iter().map(|s| s.to_string()).collect();
    head.extend(engine.outputs().iter().map(|v| v.name().to_string()));
    if explain {
        head.extend((1..=engine.n_rules()).map(|k| format!("rule{k}")));
    }
    writeln!(out, "{}", head.join(","))?;

    let mut s = engine.scratch();
    let mut x = vec![0.0; engine.n_inputs()];
    let mut row_vals = vec![0.0; names.len()];
    let mut y = vec![0.0; engine.n_outputs()];
    let mut row = 0usize;
    let mut buf = String::new();
    for (ln, l) in lines {
        let l = l.with_context(|| format!("reading line {}", ln + 1))?;
        if l.trim().is_empty() {
            continue;
        }
        row += 1;
        let f = fields(&l);
        if f.len() != names.len() {
            bail!(
                "row {row} (line {}): {} field(s), the header has {}",
                ln + 1,
                f.len(),
                names.len()
            );
        }
        for (c, v) in f.iter().enumerate() {
            row_vals[c] = v.parse::<f64>().map_err(|_| {
                anyhow!(
                    "row {row} (line {}), column '{}': '{v}' is not a number",
                    ln + 1,
                    names[c]
                )
            })?;
            // fuzzylite evaluates a NaN to "no rule fires" and prints the default
            // output: a silent wrong answer, so it is opt-in here.
            if !allow_nan && !row_vals[c].is_finite() {
                bail!(
                    "row {row} (line {}), column '{}': '{v}' is not a finite number \
                     (a NaN or infinite input gives fuzzylite's silent default output; \
                     pass --allow-nan to evaluate it anyway)",
                    ln + 1,
                    names[c]
                );
            }
        }
        for (i, &c) in col_of_input.iter().enumerate() {
            x[i] = row_vals[c];
        }
        if strict {
            engine
                .process_strict(&mut s, &x, &mut y)
                .map_err(|e| anyhow!("row {row} (line {}): {e}", ln + 1))?;
        } else {
            engine.process(&mut s, &x, &mut y);
        }
        buf.clear();
        for (k, v) in row_vals
            .iter()
            .chain(&y)
            .chain(if explain {
                engine.firing_strengths(&s)
            } else {
                &[]
            })
            .enumerate()
        {
            if k > 0 {
                buf.push(',');
            }
            // `{}` prints the shortest text that parses back to the same f64.
            use std::fmt::Write as _;
            let _ = write!(buf, "{v}");
        }
        writeln!(out, "{buf}")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const FLL: &str = "InputVariable: a
  range: 0 1
  term: lo Ramp 1 0
  term: hi Ramp 0 1
InputVariable: b
  range: 0 1
  term: hi Ramp 0 1
OutputVariable: y
  defuzzifier: WeightedAverage
  default: 0
  term: z0 Constant 0
  term: z2 Constant 2
RuleBlock:
  conjunction: AlgebraicProduct
  rule: if a is hi and b is hi then y is z2
  rule: if a is lo then y is z0
";

    fn run_csv(input: &str, explain: bool, strict: bool) -> Result<String> {
        run_with(
            input,
            &CsvOptions {
                explain,
                strict,
                allow_nan: false,
            },
        )
    }

    fn run_with(input: &str, opts: &CsvOptions) -> Result<String> {
        let e = Engine::from_fll(FLL).unwrap();
        let mut out = Vec::new();
        eval_csv(&e, input.as_bytes(), &mut out, opts)?;
        Ok(String::from_utf8(out).unwrap())
    }

    #[test]
    fn columns_in_any_order_and_round_trip_numbers() {
        let out = run_csv("b,a\n0.3,0.6\n\n1,0\n", false, false).unwrap();
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines[0], "b,a,y");
        // w1 = 0.18, w2 = 0.4: y = 0.36 / 0.58.
        let y: f64 = lines[1].split(',').nth(2).unwrap().parse().unwrap();
        assert_eq!(y, 0.18 * 2.0 / (0.18 + 0.4));
        assert_eq!(lines[2], "1,0,0");
    }

    #[test]
    fn explain_adds_firing_strengths() {
        let out = run_csv("a,b\n0.6,0.5\n", true, false).unwrap();
        let lines: Vec<&str> = out.lines().collect();
        assert_eq!(lines[0], "a,b,y,rule1,rule2");
        let v: Vec<f64> = lines[1].split(',').map(|x| x.parse().unwrap()).collect();
        assert!((v[3] - 0.3).abs() < 1e-15 && (v[4] - 0.4).abs() < 1e-15);
    }

    #[test]
    fn errors_name_row_and_column() {
        let e = run_csv("a,c\n1,2\n", false, false).unwrap_err().to_string();
        assert!(e.contains("column 2") && e.contains("'c'"), "{e}");
        let e = run_csv("a\n1\n", false, false).unwrap_err().to_string();
        assert!(e.contains("'b'"), "{e}");
        let e = run_csv("a,b\n1,2\n0.5,x\n", false, false)
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 2") && e.contains("column 'b'"), "{e}");
        let e = run_csv("a,b\n1\n", false, false).unwrap_err().to_string();
        assert!(e.contains("row 1"), "{e}");
        // Strict mode rejects what the lenient one evaluates.
        assert!(run_csv("a,b\n1.5,0.2\n", false, false).is_ok());
        let e = run_csv("a,b\n0.5,0.2\n1.5,0.2\n", false, true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("row 2") && e.contains("'a'"), "{e}");
        let e = run_csv("a,b\nnan,0.2\n", false, true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("NaN"), "{e}");
    }

    #[test]
    fn non_finite_inputs_are_rejected_unless_allowed() {
        for (input, row, col) in [
            ("a,b\n0.5,0.5\nnan,0.2\n", "row 2", "column 'a'"),
            ("a,b\n0.5,NaN\n", "row 1", "column 'b'"),
            ("b,a\ninf,0.2\n", "row 1", "column 'b'"),
            ("a,b\n-inf,0.2\n", "row 1", "column 'a'"),
        ] {
            let e = run_csv(input, false, false).unwrap_err().to_string();
            assert!(
                e.contains(row) && e.contains(col) && e.contains("--allow-nan"),
                "{input:?}: {e}"
            );
        }
        // fuzzylite's behaviour on request: no rule fires, y is its default 0.
        let allow = CsvOptions {
            allow_nan: true,
            ..CsvOptions::default()
        };
        let out = run_with("a,b\nnan,0.2\n", &allow).unwrap();
        assert_eq!(out.lines().nth(1), Some("NaN,0.2,0"), "{out}");
    }
}
