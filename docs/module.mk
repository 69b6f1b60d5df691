# docs/: the shell blocks of README.md and docs/operating.md marked ```sh safe run as written
INTEGRATION_TESTS += tests/integration/doc_blocks.sh
# docs/: every long option the reference pages give one of the project's programs is in its -h
INTEGRATION_TESTS += tests/integration/doc_options.sh
