# Source this to keep every parex process of this shell on loopback:
#   . configs/dds/env.sh
_parex_dds_dir=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
export CYCLONEDDS_URI="file://${_parex_dds_dir}/cyclonedds-loopback.xml"
export FASTRTPS_DEFAULT_PROFILES_FILE="${_parex_dds_dir}/fastdds-loopback.xml"
unset _parex_dds_dir
