use clap::Parser;
use robofish::cli::{Cli, UsageError, run};
use robofish::recording::RecordingError;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The run finished its files and said what it did before returning this.
            if let Some(stop) = e.downcast_ref::<robofish::platform::StoppedBySignal>() {
                return ExitCode::from(stop.exit_code());
            }
            if robofish::cli::output::is_broken_pipe(&e) {
                // The reader of our output went away (`robofish inspect FILE | head -1`): what it
                // wanted it has; there is nobody left to tell.
                return ExitCode::SUCCESS;
            }
            robofish::cli::output::warn_line(&format!("robofish: {e:#}"));
            if e.downcast_ref::<UsageError>().is_some()
                || e.downcast_ref::<RecordingError>().is_some()
            {
                ExitCode::from(2)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
