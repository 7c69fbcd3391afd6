//! The `bbm` binary: parse the command line, run the tool, report errors, exit.
//! Everything else lives in the library (`bbm::cli`).

fn main() {
    bbm::cli::main()
}
