//! lfdctl: the one command-line tool of lfd (model, learn, sim, goal, status, stats, demo).

fn main() {}
