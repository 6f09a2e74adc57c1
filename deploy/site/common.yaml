# What every exo service of the site shares, beside the DDS domain and transport of its host
# (deploy/systemd/install.sh writes the host's site.yaml: a `dds:` line for the host, then the
# lines below). Each service reads the site file with --site FILE; a key set both here and in
# the service's own file must have the same value there, or the service exits with code 2
# naming the key (docs/deployment.md). Only keys every service reads belong here: log, status,
# dds. Joint names and the cycle rate are in config/frame_map.yaml, which exo_can_io and
# exo_sim both read.
log: {format: json}
status: {period_s: 1.0}
