//! The whole `bbm` CLI with one more model in it: `minnaert.rs` registers itself with
//! `inventory::submit!` like bbm's own models, so `list`, `render-sphere`, `plot`, `check` and
//! the importer see `Minnaert` as soon as this crate links the file.

mod minnaert;

fn main() {
    bbm::cli::main()
}
