//! Work a library below robofish may panic in on bad bytes (Rerun's and Arrow's decoders, on a
//! damaged recording), run so that a panic is an error robofish reports, not the end of the
//! process: the panic is caught, and its message kept for the report instead of printed.

use std::cell::{Cell, RefCell};
use std::sync::Once;

thread_local! {
    /// Set while this thread runs contained work: its panics are not printed.
    static CONTAINED: Cell<bool> = const { Cell::new(false) };
    /// The message of the last contained panic on this thread.
    static MESSAGE: RefCell<Option<String>> = const { RefCell::new(None) };
}

static HOOK: Once = Once::new();

/// Installs, once, a panic hook that is silent for contained work and hands every other panic
/// to the hook that was there before (the default one, or the interface's).
fn install_hook() {
    HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if CONTAINED.with(Cell::get) {
                let text = info
                    .payload()
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| info.payload().downcast_ref::<String>().cloned())
                    .unwrap_or_else(|| "a panic without a message".into());
                let place = info
                    .location()
                    .map(|l| format!(" ({}:{})", l.file(), l.line()))
                    .unwrap_or_default();
                MESSAGE.with(|m| *m.borrow_mut() = Some(format!("{text}{place}")));
            } else {
                previous(info);
            }
        }));
    });
}

/// Runs `work`; a panic inside it comes back as `Err` with its message (and nothing is
/// printed). Only for work whose state is thrown away when it fails (a decoder of a file).
pub fn contain<T>(work: impl FnOnce() -> T) -> Result<T, String> {
    install_hook();
    let was = CONTAINED.with(|c| c.replace(true));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
    CONTAINED.with(|c| c.set(was));
    result.map_err(|_| {
        MESSAGE
            .with(|m| m.borrow_mut().take())
            .unwrap_or_else(|| "a panic without a message".into())
    })
}

#[cfg(test)]
mod tests {
    use super::contain;

    #[test]
    fn a_panic_inside_is_an_error_with_its_message_and_work_that_returns_is_its_value() {
        assert_eq!(contain(|| 41 + 1), Ok(42));
        let e = contain(|| -> u8 { panic!("bad bytes at {}", 7) }).unwrap_err();
        assert!(e.starts_with("bad bytes at 7"), "{e}");
        // Nested: the inner one is contained and the outer goes on.
        assert_eq!(contain(|| contain(|| panic!("inner")).is_err()), Ok(true));
    }
}
