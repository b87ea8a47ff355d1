# Shell helpers shared by deploy/check-dockerfile-packages.sh and tests/deploy/check_deploy.sh.

# True when $1 is one of the remaining arguments (no pipe: grep -q under pipefail
# can fail on the writer's SIGPIPE when the machine is busy).
in_list() {
  local needle=$1 item
  shift
  for item in "$@"; do [ "$item" = "$needle" ] && return 0; done
  return 1
}
