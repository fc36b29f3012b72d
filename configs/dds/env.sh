# Source this to keep every parex process of this shell on loopback (sh, dash, bash, zsh):
#   . configs/dds/env.sh                       # from a checkout
#   . /usr/share/parex/configs/dds/env.sh      # installed
# It sets CYCLONEDDS_URI and FASTRTPS_DEFAULT_PROFILES_FILE to the loopback profiles beside it.
# A POSIX sh cannot tell where a sourced file lies: there, set PAREX_DDS_DIR to this folder, or
# source it from the folder that holds configs/ (or have parex installed). A profile that is not
# there is an error (status 1), never a silent fallback to the vendors' defaults.
_parex_dds_dir=${PAREX_DDS_DIR:-}
if [ -z "$_parex_dds_dir" ] && [ -n "${BASH_SOURCE:-}" ]; then
  _parex_dds_dir=$(dirname -- "$BASH_SOURCE")
elif [ -z "$_parex_dds_dir" ] && [ -n "${ZSH_VERSION:-}" ]; then
  eval '_parex_dds_dir=$(dirname -- "${(%):-%x}")'
fi
if [ -z "$_parex_dds_dir" ]; then
  for _parex_try in ./configs/dds ./dds . /usr/share/parex/configs/dds; do
    if [ -f "$_parex_try/env.sh" ] && [ -f "$_parex_try/cyclonedds-loopback.xml" ]; then
      _parex_dds_dir=$_parex_try
      break
    fi
  done
  unset _parex_try
fi
_parex_dds_dir=$(cd "${_parex_dds_dir:-/nonexistent}" 2>/dev/null && pwd)
if [ -n "$_parex_dds_dir" ] && [ -f "$_parex_dds_dir/cyclonedds-loopback.xml" ] && [ -f "$_parex_dds_dir/fastdds-loopback.xml" ]; then
  export CYCLONEDDS_URI="file://$_parex_dds_dir/cyclonedds-loopback.xml"
  export FASTRTPS_DEFAULT_PROFILES_FILE="$_parex_dds_dir/fastdds-loopback.xml"
  unset _parex_dds_dir
else
  echo "configs/dds/env.sh: no loopback profiles found (looked in ${PAREX_DDS_DIR:-the folder of env.sh, ./configs/dds and /usr/share/parex/configs/dds}): set PAREX_DDS_DIR to the folder that holds cyclonedds-loopback.xml and fastdds-loopback.xml" >&2
  unset _parex_dds_dir
  false
fi
