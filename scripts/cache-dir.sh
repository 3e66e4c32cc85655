# Sourced by the scripts. What a fresh clone would otherwise make again
# (the compiler cache, the armhf sysroot, the robot VM's image) lives here,
# outside every clone, so that all clones on a machine share it; each entry
# is keyed by the recipe that makes it, so a change rebuilds it.
# CORVID_CACHE_DIR moves it; removing it only costs time.
corvid_cache=${CORVID_CACHE_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/corvid}
