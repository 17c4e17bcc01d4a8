# Sourced first thing by the shell end-to-end tests (install, deploy scripts,
# example plug-in): as root, re-runs the calling script, with its arguments,
# inside a network namespace that has only `lo`, so no DDS packet can leave
# the machine (the network rule of docs/farm.md). Not executable on its own.
if [ "$(id -u)" -eq 0 ] && [ -z "${CAFARM_IN_PRIVATE_NET:-}" ] && unshare -n true 2>/dev/null; then
  exec env CAFARM_IN_PRIVATE_NET=1 unshare -n bash -c 'ip link set lo up && exec bash "$0" "$@"' "$0" "$@"
fi
