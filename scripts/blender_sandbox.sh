# Sourced by scripts/demo.sh and scripts/run_blender_tests.sh: a throw-away Blender user config.
#
#   blender_sandbox NAME FLAG_VAR
#
# Makes the directory SANDBOX=$TMPDIR/NAME.XXXXXX (removed on exit: sets the EXIT trap), points
# BLENDER_USER_SCRIPTS/_CONFIG/_DATAFILES into it (with scripts/addons created) and exports FLAG_VAR=1,
# so the Blender scripts know they run sandboxed.
blender_sandbox() {
  SANDBOX="$(mktemp -d "${TMPDIR:-/tmp}/$1.XXXXXX")"
  trap 'rm -rf "$SANDBOX"' EXIT
  export BLENDER_USER_SCRIPTS="$SANDBOX/scripts"
  export BLENDER_USER_CONFIG="$SANDBOX/config"
  export BLENDER_USER_DATAFILES="$SANDBOX/datafiles"
  export "$2=1"
  mkdir -p "$BLENDER_USER_SCRIPTS/addons" "$BLENDER_USER_CONFIG" "$BLENDER_USER_DATAFILES"
}
