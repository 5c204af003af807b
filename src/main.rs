//! The `cablespace` binary: see `cablespace --help`.
fn main() {
    std::process::exit(cablespace_cli::main());
}
