//! `unwind_probe(depth)` panics `depth` frames down and catches it at the C boundary,
//! like every FMI entry of the FMUs does. Returns 1 when the panic was caught with its
//! message and every frame's guard was dropped on the way up, 0 otherwise. If unwinding
//! did not work the process would abort instead.

use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};

const MESSAGE: &str = "unwind probe";

struct Guard<'a>(&'a Cell<u32>);

impl Drop for Guard<'_> {
    fn drop(&mut self) {
        self.0.set(self.0.get() + 1);
    }
}

#[inline(never)]
fn descend(depth: u32, dropped: &Cell<u32>) -> u32 {
    let _guard = Guard(dropped);
    if std::hint::black_box(depth) == 0 {
        panic!("{MESSAGE}");
    }
    descend(depth - 1, dropped) + 1
}

#[no_mangle]
pub extern "C" fn unwind_probe(depth: u32) -> i32 {
    std::panic::set_hook(Box::new(|_| {}));
    let dropped = Cell::new(0);
    let outcome = catch_unwind(AssertUnwindSafe(|| descend(depth, &dropped)));
    let message_kept = outcome.as_ref().err().and_then(|p| p.downcast_ref::<String>()).is_some_and(|m| m == MESSAGE);
    i32::from(message_kept && dropped.get() == depth + 1)
}
