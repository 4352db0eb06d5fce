//! Where a unit's log messages go: echoed to stderr with the unit's name and kept in a list, so an
//! error can carry what the unit said.

use std::fmt;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use model_description::FmiVersion;

use crate::status::Status;

/// One message logged by a unit through the FMI logger callback.
#[derive(Debug, Clone, PartialEq)]
pub struct LogMessage {
    /// The instance name the unit passed.
    pub instance: String,
    /// The status the unit attached to the message.
    pub status: Status,
    /// The log category (e.g. `logStatusError`).
    pub category: String,
    /// The formatted text.
    pub text: String,
    /// The FMI version of the unit (its statuses are named after it: `fmi3Error`).
    pub version: FmiVersion,
}

impl fmt::Display for LogMessage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let major = match self.version {
            FmiVersion::Fmi2 => 2,
            FmiVersion::Fmi3 => 3,
        };
        write!(
            f,
            "[{}] {} {}: {}",
            self.instance,
            self.status.named(major),
            self.category,
            self.text
        )
    }
}

/// How many messages a sink keeps; the oldest are dropped past it (a chatty unit over a long run
/// must not grow memory without bound).
pub const KEPT_MESSAGES: usize = 10_000;

/// The per-instance destination of log messages.
#[derive(Debug)]
pub struct LogSink {
    unit: String,
    echo: bool,
    messages: std::collections::VecDeque<LogMessage>,
    /// Total messages ever recorded, so callers can find the ones logged after a mark; shared
    /// (see [`LogSink::counter`]) so that a mark can be taken without the sink's lock.
    recorded: Arc<AtomicU64>,
}

impl LogSink {
    /// A sink for unit `unit`; `echo` prints each message to stderr as it arrives.
    pub fn new(unit: &str, echo: bool) -> Self {
        Self {
            unit: unit.to_owned(),
            echo,
            messages: std::collections::VecDeque::new(),
            recorded: Arc::new(AtomicU64::new(0)),
        }
    }

    /// Stores (and possibly echoes) one message.
    pub fn record(&mut self, message: LogMessage) {
        if self.echo {
            eprintln!("{}: {message}", self.unit);
        }
        if self.messages.len() == KEPT_MESSAGES {
            self.messages.pop_front();
        }
        self.messages.push_back(message);
        // Written only here, under the sink's lock; read lock-free through `counter`.
        self.recorded
            .store(self.recorded.load(Ordering::Relaxed) + 1, Ordering::Release);
    }

    /// A mark to pass to [`LogSink::since`].
    pub fn mark(&self) -> u64 {
        self.recorded.load(Ordering::Acquire)
    }

    /// The count of messages ever recorded, readable without locking the sink: its value is
    /// what [`LogSink::mark`] returns (the master takes a mark before every FMI call).
    pub fn counter(&self) -> Arc<AtomicU64> {
        Arc::clone(&self.recorded)
    }

    /// The messages recorded after `mark` (those still kept).
    pub fn since(&self, mark: u64) -> Vec<LogMessage> {
        let new = (self.mark() - mark).min(self.messages.len() as u64) as usize;
        self.messages
            .iter()
            .skip(self.messages.len() - new)
            .cloned()
            .collect()
    }

    /// Every message kept.
    pub fn messages(&self) -> Vec<LogMessage> {
        self.messages.iter().cloned().collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(text: &str) -> LogMessage {
        LogMessage {
            version: FmiVersion::Fmi2,
            instance: "i".into(),
            status: Status::Error,
            category: "logStatusError".into(),
            text: text.into(),
        }
    }

    #[test]
    fn since_returns_only_messages_after_the_mark() {
        let mut sink = LogSink::new("Unit", false);
        sink.record(message("before"));
        let mark = sink.mark();
        let counter = sink.counter();
        sink.record(message("after 1"));
        sink.record(message("after 2"));
        let texts: Vec<String> = sink.since(mark).into_iter().map(|m| m.text).collect();
        assert_eq!(texts, ["after 1", "after 2"]);
        // The counter handed out before sees the records made after it was taken.
        assert_eq!(counter.load(Ordering::Acquire), mark + 2);
        assert_eq!(sink.mark(), mark + 2);
        assert_eq!(sink.messages().len(), 3);
    }

    #[test]
    fn sink_keeps_a_bounded_number_of_messages() {
        let mut sink = LogSink::new("Unit", false);
        for i in 0..KEPT_MESSAGES + 5 {
            sink.record(message(&i.to_string()));
        }
        let kept = sink.messages();
        assert_eq!(kept.len(), KEPT_MESSAGES);
        assert_eq!(kept[0].text, "5");
        assert_eq!(sink.since(0).len(), KEPT_MESSAGES);
    }
}
