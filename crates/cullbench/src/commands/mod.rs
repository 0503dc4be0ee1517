//! The top layer: one file per subcommand, each turning the parsed arguments (`cli`) into calls
//! of the layers below (`config`, `mesh`, `run`, `analysis`, `report`, `results`) and an exit code
//! (0 ok, 1 ran and found a difference, 2 error).

pub mod ab;
pub mod compare;
pub mod history;
pub mod merge;
pub mod meshgen;
pub mod render;
pub mod report;
pub mod run;
pub mod stats;
pub mod version;

use crate::cli::{Cli, Command};
use anyhow::Result;
use std::process::ExitCode;

/// Whether the command promised JSON on stdout (`--json`, `--format json`).
fn prints_json(c: &Command) -> bool {
    match c {
        Command::Render(a) => a.json,
        Command::Stats(a) => a.json,
        Command::Version(a) => a.json,
        Command::Compare(a) => a.format == "json",
        Command::Ab(a) => a.format == "json",
        _ => false,
    }
}

/// Runs the command; one that promised JSON on stdout prints `{"error": ...}` there when it
/// fails (beside the message on stderr), so a script reading stdout never gets nothing.
pub fn dispatch(cli: Cli) -> Result<ExitCode> {
    let json = prints_json(&cli.command);
    let judges = matches!(cli.command, Command::Compare(_) | Command::Ab(_));
    let r = dispatch_command(cli);
    if json && let Err(e) = &r {
        let msg = crate::results::escape::message(&format!("{e:#}"));
        let v = if judges {
            serde_json::json!({ "error": msg, "difference": null })
        } else {
            serde_json::json!({ "error": msg })
        };
        println!("{}", crate::results::escape::json(&v));
    }
    r
}

fn dispatch_command(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Render(a) => render::run(&a),
        Command::Stats(a) => stats::run(&a),
        Command::Meshgen(a) => meshgen::run(&a),
        Command::Run(a) if a.shards.is_some() || a.engine.engine != "local" => {
            let engine = crate::run::engine::Engine::parse(&a.engine.engine, a.engine.jobs)?;
            let Some(n) = a.shards else { anyhow::bail!("--engine {} needs --shards N", engine.name()) };
            if crate::analysis::compare::parse_metric(&a.metric)? {
                anyhow::bail!(
                    "--metric instructions counts one whole run: run it without --shards (or count the merged \
                     run's experiment with `ab`)"
                );
            }
            run::run_sharded(&a.file, a.out, a.quick, n, engine)
        }
        Command::Run(a) => {
            let count = crate::analysis::compare::parse_metric(&a.metric)?;
            let options = crate::analysis::compare::Options::for_metric(count, None, !a.no_timing);
            let folder = run::Folder { out: a.out, resume: a.resume, overwrite: a.overwrite };
            let baseline = a.baseline.as_deref().map(|b| (b, options));
            run::run(&a.file, folder, a.quick, a.shard.as_deref(), baseline, count)
        }
        Command::Reproduce(a) => {
            run::reproduce(run::Folder { out: a.out, resume: a.resume, overwrite: a.overwrite }, a.quick)
        }
        Command::Merge(a) => merge::run(&a.dirs, &a.out),
        Command::Report(a) => report::run(&a.dir, a.renders),
        Command::Compare(a) => {
            let count = crate::analysis::compare::parse_metric(&a.metric)?;
            let options = crate::analysis::compare::Options::for_metric(count, a.min_effect, !a.no_timing);
            let ask = compare::Ask { options, format: &a.format, require_judged: a.require_judged };
            compare::run(&a.baseline, &a.new, &ask)
        }
        Command::Version(a) => version::run(a.json),
        Command::History(h) => history::run(h),
        Command::Ab(a) => ab::run(&a),
    }
}
