fn main() -> std::process::ExitCode {
    shyway_server::cli::run()
}
