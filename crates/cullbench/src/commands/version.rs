//! `cullbench version`: the version and the build commit of this binary (`results::build`).

use crate::results::BuildInfo;
use anyhow::Result;
use std::process::ExitCode;

pub fn run(json: bool) -> Result<ExitCode> {
    let b = BuildInfo::this();
    if json {
        println!("{}", serde_json::to_string(&b)?);
    } else {
        println!("cullbench {}\n{}, {} build", b.describe(), b.rustc, b.profile);
    }
    Ok(ExitCode::SUCCESS)
}
