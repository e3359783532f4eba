//! The vkrt command line: render | info | bench | view | merge | compare | test | .... Each subcommand is a module of `cli`;
//! this file parses the arguments and maps errors to exit codes.

mod cli;

use clap::Parser;
use cli::args::{Cli, Command};
use std::process::ExitCode;
use vkrt::gpu::GpuError;

/// Exit codes scripts can rely on.
const EXIT_USAGE: u8 = 2;
const EXIT_NO_DEVICE: u8 = 3;

fn main() -> ExitCode {
    cli::process_start();
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => cli::render::run(*args),
        Command::Info => cli::info::run(),
        Command::Bench(args) => cli::bench::run(args),
        Command::View(args) => cli::view::run(args),
        Command::Export(args) => cli::export::run(args),
        Command::Merge(args) => cli::merge::run(args),
        Command::Cameras(args) => cli::cameras::run(args),
        Command::SceneInfo(args) => cli::scene_info::run(args),
        Command::Compare(args) => cli::compare::run(args),
        Command::Test(args) => cli::test_run::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vkrt: {e:#}");
            if e.downcast_ref::<cli::compare::Different>().is_some() {
                ExitCode::FAILURE
            } else if let Some(i) = e.downcast_ref::<cli::interrupt::Interrupted>() {
                ExitCode::from(i.status)
            } else if e.downcast_ref::<cli::UsageError>().is_some() {
                ExitCode::from(EXIT_USAGE)
            } else if matches!(
                e.downcast_ref::<GpuError>(),
                Some(GpuError::NoSuitableDevice(_))
            ) {
                ExitCode::from(EXIT_NO_DEVICE)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
