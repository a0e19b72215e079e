//! Plant physics, no FMI.
