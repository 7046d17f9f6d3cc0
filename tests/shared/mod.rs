//! What the FMI 2.0 and the FMI 3.0 tests share: the state-table machinery both standards' tables
//! run through, and the filter that keeps injected panics quiet.
#![allow(dead_code)]

pub mod state_table;

/// Keeps the panics injected by the boundaries' test hooks (`pneumatic_robot::fmi2::testing`,
/// `fmi3::testing`) out of the test output (with
/// RUST_BACKTRACE set each would print a backtrace); every other panic is reported as usual.
pub fn quiet_injected_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let text = info
                .payload()
                .downcast_ref::<String>()
                .map(String::as_str)
                .or_else(|| info.payload().downcast_ref::<&str>().copied())
                .unwrap_or("");
            if !text.contains("panic injected by a test hook") {
                default(info);
            }
        }));
    });
}
