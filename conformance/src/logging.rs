//! Log capture: rust-fmi's C logger forwards every FMU message to the `log` crate with
//! module path "logger" and the instance name as target; [`init_logging`] collects them
//! and [`take_messages`] hands them to the test that owns the instances.

use std::sync::{Mutex, OnceLock};

/// One message an FMU sent through the importer's logger.
#[derive(Clone, Debug)]
pub struct Message {
    pub instance: String,
    pub level: log::Level,
    pub text: String,
}

static MESSAGES: Mutex<Vec<Message>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        if record.module_path() == Some("logger") {
            MESSAGES.lock().unwrap_or_else(|p| p.into_inner()).push(Message {
                instance: record.target().to_string(),
                level: record.level(),
                text: record.args().to_string(),
            });
        }
    }
    fn flush(&self) {}
}

pub fn init_logging() {
    static ONCE: OnceLock<()> = OnceLock::new();
    ONCE.get_or_init(|| {
        if log::set_logger(&Capture).is_ok() {
            log::set_max_level(log::LevelFilter::Trace);
        }
    });
}

/// Removes and returns the messages of the instances whose name starts with `prefix`.
pub fn take_messages(prefix: &str) -> Vec<Message> {
    let mut all = MESSAGES.lock().unwrap_or_else(|p| p.into_inner());
    let (mine, rest): (Vec<_>, Vec<_>) = all.drain(..).partition(|m| m.instance.starts_with(prefix));
    *all = rest;
    mine
}
