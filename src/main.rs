fn main() {
    std::process::exit(cablespace_cli::main());
}
