//! Dense triangle cloth for the simulated cell (see the module list in the crate docs).
