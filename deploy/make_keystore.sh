#!/usr/bin/env bash
# Creates a DDS-Security keystore for the quad_sdre services with openssl (Fast DDS builtin
# plugins: authentication builtin.PKI-DH, access control builtin.Access-Permissions, cryptography
# builtin.AES-GCM-GMAC). docs/security.md describes the layout, the governance and each role's
# permissions.
#
#   bash deploy/make_keystore.sh DIR            # create DIR (nothing is done if DIR is complete)
#   bash deploy/make_keystore.sh --force DIR    # replace DIR's contents with a new keystore
#
# DIR/ca.pem            the CA certificate: identity CA and permissions CA of every participant
# DIR/ca_key.pem        the CA's private key (only this script needs it: keep it off vehicles)
# DIR/governance.p7s    signed governance (governance.xml is its text)
# DIR/<role>/cert.pem   the identity certificate of a role, signed by the CA
# DIR/<role>/key.pem    its private key
# DIR/<role>/permissions.p7s  its signed permissions (permissions.xml is the text)
# Roles: plant, controller, monitor, operator (quadctl).
#
# Environment:
#   KEYSTORE_DAYS       validity of the CA, the identities and the permissions [days] (3650)
#   KEYSTORE_VEHICLES   vehicle ids the identities may act for, e.g. "1 2"; default "*" (all).
#                       Each vehicle is the DDS partition quad_vehicle_<id> (docs/security.md).
#   KEYSTORE_NOT_BEFORE, KEYSTORE_NOT_AFTER  explicit validity of the role identities, as
#                       YYYYMMDDHHMMSSZ (for tests of expired identities); default: from a
#                       day ago to DAYS from now
#   KEYSTORE_CN_PREFIX  common-name prefix of the CA and the identities ("quad_sdre")
#   KEYSTORE_PROTECTION protection of every RTPS message: ENCRYPT (default: encrypted and
#                       authenticated), SIGN (authenticated only) or NONE (authentication and
#                       access control at discovery only; the data travels in clear and
#                       unauthenticated: for latency tests on a closed network, see
#                       docs/security.md, Cost)
# Exit status: 0 done, 2 bad arguments, 1 an openssl step failed.
set -euo pipefail

usage() {
  awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "${BASH_SOURCE[0]}"
}

force=0
dir=""
while [ $# -gt 0 ]; do
  case "$1" in
    --force) force=1 ;;
    -h|--help) usage; exit 0 ;;
    -*) echo "make_keystore.sh: unknown option '$1' (allowed: --force, --help)" >&2; exit 2 ;;
    *)
      if [ -n "$dir" ]; then
        echo "make_keystore.sh: one keystore directory expected, got '$dir' and '$1'" >&2
        exit 2
      fi
      dir="$1" ;;
  esac
  shift
done
if [ -z "$dir" ]; then
  echo "make_keystore.sh: no keystore directory given (usage: make_keystore.sh [--force] DIR)" >&2
  exit 2
fi
command -v openssl >/dev/null || {
  echo "make_keystore.sh: openssl not found (deploy/install_deps.sh installs it)" >&2; exit 1; }

days="${KEYSTORE_DAYS:-3650}"
if ! [[ "$days" =~ ^[0-9]+$ ]] || [ "$days" -lt 1 ] || [ "$days" -gt 36500 ]; then
  echo "make_keystore.sh: KEYSTORE_DAYS='$days' must be an integer in [1, 36500]" >&2; exit 2
fi
vehicles="${KEYSTORE_VEHICLES:-*}"
set -f  # "*" is a vehicle pattern, not a file glob
read -r -a vehicle_list <<<"$vehicles"
set +f
for v in "${vehicle_list[@]}"; do
  if [ "$v" != "*" ] && ! [[ "$v" =~ ^[0-9]+$ ]]; then
    echo "make_keystore.sh: KEYSTORE_VEHICLES='$vehicles': each entry must be a vehicle id" \
         "(unsigned integer) or *" >&2
    exit 2
  fi
done
for var in KEYSTORE_NOT_BEFORE KEYSTORE_NOT_AFTER; do
  val="${!var:-}"
  if [ -n "$val" ] && ! [[ "$val" =~ ^[0-9]{14}Z$ ]]; then
    echo "make_keystore.sh: $var='$val' must be YYYYMMDDHHMMSSZ (UTC)" >&2; exit 2
  fi
done
protection="${KEYSTORE_PROTECTION:-ENCRYPT}"
case "$protection" in
  ENCRYPT|SIGN|NONE) ;;
  *) echo "make_keystore.sh: KEYSTORE_PROTECTION='$protection': allowed ENCRYPT, SIGN, NONE" >&2
     exit 2 ;;
esac
cn="${KEYSTORE_CN_PREFIX:-quad_sdre}"
if ! [[ "$cn" =~ ^[A-Za-z0-9_.-]{1,40}$ ]]; then
  echo "make_keystore.sh: KEYSTORE_CN_PREFIX='$cn' must be 1-40 of [A-Za-z0-9_.-]" >&2; exit 2
fi

roles="plant controller monitor operator"
complete() {
  [ -s "$dir/ca.pem" ] && [ -s "$dir/governance.p7s" ] || return 1
  for r in $roles; do
    for f in cert.pem key.pem permissions.p7s; do [ -s "$dir/$r/$f" ] || return 1; done
  done
}
if [ "$force" = 0 ] && complete; then
  echo "keystore $dir exists (use --force to replace it)"
  exit 0
fi
if [ -e "$dir" ] && [ ! -d "$dir" ]; then
  echo "make_keystore.sh: '$dir' exists and is not a directory" >&2; exit 2
fi
mkdir -p "$dir"
dir="$(cd "$dir" && pwd)"
umask 077
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

run() {  # an openssl step; its output only on failure
  if ! "$@" >"$work/log" 2>&1; then
    echo "make_keystore.sh: failed: $*" >&2
    cat "$work/log" >&2
    exit 1
  fi
}

# The CA (ECDSA P-256 with SHA-256: the signature algorithm Fast DDS's PKI-DH expects).
run openssl ecparam -name prime256v1 -genkey -noout -out "$dir/ca_key.pem"
run openssl req -new -x509 -sha256 -key "$dir/ca_key.pem" -out "$dir/ca.pem" -days "$days" \
  -subj "/O=$cn/CN=${cn}_ca"

# openssl ca keeps a database; a throw-away one per run (serials are random).
mkdir -p "$work/newcerts"
: >"$work/index.txt"
cat >"$work/ca.cnf" <<EOF
[ ca ]
default_ca = quad_ca
[ quad_ca ]
dir = $work
database = $work/index.txt
new_certs_dir = $work/newcerts
certificate = $dir/ca.pem
private_key = $dir/ca_key.pem
rand_serial = yes
default_md = sha256
default_days = $days
policy = quad_policy
unique_subject = no
copy_extensions = none
x509_extensions = quad_identity
[ quad_policy ]
organizationName = supplied
commonName = supplied
[ quad_identity ]
basicConstraints = CA:FALSE
keyUsage = digitalSignature, keyAgreement
EOF

# From a day ago: a host whose clock is a little behind the CA's still accepts them.
now="$(date -u -d '-1 day' +%Y%m%d%H%M%SZ)"
end="$(date -u -d "+$days days" +%Y%m%d%H%M%SZ)"
cert_start="${KEYSTORE_NOT_BEFORE:-$now}"
cert_end="${KEYSTORE_NOT_AFTER:-$end}"
iso() {  # YYYYMMDDHHMMSSZ -> YYYY-MM-DDTHH:MM:SS (permissions validity)
  echo "${1:0:4}-${1:4:2}-${1:6:2}T${1:8:2}:${1:10:2}:${1:12:2}"
}

# Partitions the identities may use: quad_vehicle_<id> per vehicle (services/dds/dds_node.h).
partitions=""
for v in "${vehicle_list[@]}"; do
  partitions="$partitions<partition>quad_vehicle_$v</partition>"
done

sign() {  # S/MIME-signed document, as the builtin access control plugin reads it
  run openssl smime -sign -in "$1" -text -out "$2" -signer "$dir/ca.pem" -inkey "$dir/ca_key.pem"
}

# Governance: only authenticated participants join (join access control), discovery and
# liveliness are encrypted, every RTPS message is encrypted and authenticated (rtps protection
# ENCRYPT, or as KEYSTORE_PROTECTION says), and each topic is read and written only as the
# permissions allow. Payload and submessage protection are NONE: the whole message is already
# protected once. (Submessage protection was tried: it matched new participants slower and cost
# more; docs/security.md, Known limits.)
cat >"$dir/governance.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>232</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>$protection</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>NONE</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
sign "$dir/governance.xml" "$dir/governance.p7s"

# Topic lists of each role (the topic table: services/dds/topics.h). The monitor's filtered
# readers (every n-th cycle) are checked against their related topic.
topics() {
  printf '<topics>'
  for t in $1; do printf '<topic>quad/%s</topic>' "$t"; done
  printf '</topics>'
}
declare -A publish subscribe
publish[plant]="vehicle_state plant_report"
subscribe[plant]="control_command"
publish[controller]="control_command controller_status"
subscribe[controller]="vehicle_state swap_request"
publish[monitor]=""
subscribe[monitor]="vehicle_state control_command controller_status plant_report"
publish[operator]="swap_request"
subscribe[operator]="controller_status plant_report"

for r in $roles; do
  mkdir -p "$dir/$r"
  run openssl ecparam -name prime256v1 -genkey -noout -out "$dir/$r/key.pem"
  run openssl req -new -sha256 -key "$dir/$r/key.pem" -out "$work/$r.csr" -subj "/O=$cn/CN=${cn}_$r"
  run openssl ca -batch -notext -config "$work/ca.cnf" -startdate "$cert_start" \
    -enddate "$cert_end" -in "$work/$r.csr" -out "$dir/$r/cert.pem"
  rules=""
  [ -n "${publish[$r]}" ] && rules="$rules<publish>$(topics "${publish[$r]}")<partitions>$partitions</partitions></publish>"
  [ -n "${subscribe[$r]}" ] && rules="$rules<subscribe>$(topics "${subscribe[$r]}")<partitions>$partitions</partitions></subscribe>"
  cat >"$dir/$r/permissions.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="${cn}_$r">
      <subject_name>CN=${cn}_$r,O=$cn</subject_name>
      <validity>
        <not_before>$(iso "$cert_start")</not_before>
        <not_after>$(iso "$cert_end")</not_after>
      </validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        $rules
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
  sign "$dir/$r/permissions.xml" "$dir/$r/permissions.p7s"
done
chmod 600 "$dir/ca_key.pem" "$dir"/*/key.pem
chmod 644 "$dir/ca.pem" "$dir/governance.p7s" "$dir/governance.xml" "$dir"/*/cert.pem \
  "$dir"/*/permissions.*
chmod 755 "$dir" "$dir"/*/
echo "keystore $dir created: roles $roles, vehicles $vehicles, RTPS protection $protection," \
  "identities valid $cert_start .. $cert_end"
