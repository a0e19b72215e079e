//! Controller logic, no FMI.
