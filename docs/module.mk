# docs/: the shell blocks of README.md and docs/operating.md marked ```sh safe run as written
INTEGRATION_TESTS += tests/integration/doc_blocks.sh
