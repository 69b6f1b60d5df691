# deploy/: the robot computer's systemd units (one per node) and the networkd file for can0,
# installed by make install with PREFIX written in (docs/operating.md section 8).
DEPLOY_UNITS := $(wildcard deploy/*.service deploy/*.target)
DEPLOY_NETWORK := deploy/80-hrl-can0.network
# make install into a temporary prefix, the installed stack run with the source tree hidden, the
# units checked by systemd-analyze verify (tests/integration/install_tree.sh)
INTEGRATION_TESTS += tests/integration/install_tree.sh
