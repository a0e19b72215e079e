//! The project's author, copyright and licence, declared once for every FMU it builds.

use crate::variable::Publisher;

/// Both FMUs of this project: dual licensed MIT or Apache-2.0, as the Cargo workspace;
/// the texts are the repository's `LICENSE-MIT` and `LICENSE-APACHE`.
pub const PROJECT: Publisher = Publisher {
    author: "pneumatic-fmu project",
    copyright: "Copyright (c) 2026 the pneumatic-fmu contributors",
    license:
        "MIT OR Apache-2.0, at your option (texts: documentation/LICENSE-MIT.txt, documentation/LICENSE-APACHE.txt)",
    license_files: &[
        ("LICENSE-MIT.txt", include_str!("../../LICENSE-MIT")),
        ("LICENSE-APACHE.txt", include_str!("../../LICENSE-APACHE")),
    ],
};
