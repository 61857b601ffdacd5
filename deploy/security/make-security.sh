#!/bin/bash
# make-security.sh: the DDS Security files of a startrack installation, made with openssl only
# (OpenSSL 3.0). docs/operations.md "DDS Security" describes the files and their rotation.
set -euo pipefail

usage() {
  cat <<'EOF'
Usage: make-security.sh COMMAND DIR [options]

Makes the DDS Security files (OMG DDS Security 1.1, Cyclone DDS's builtin plugins) of a
startrack installation in DIR, with openssl only. Idempotent: a file that exists is kept (run
`all` again after adding a sensor: only the new identity is made; nothing is re-issued).

Commands:
  all DIR [--sensor ID]... [--protection sign|encrypt] [--days N] [--domain N]
      The two CAs, governance, and the identities startrackd-ID (one per --sensor; default
      one sensor "startrack"), engineer (the calibration engineer's tool: may write
      CalibrationRequest), navigation (may write ShipPosition and startrack/BaseAttitude) and
      monitor (read only).
  ca DIR
      The identity CA (ca/identity_ca.{pem,key}) and the permissions CA
      (ca/permissions_ca.{pem,key}), 10 years.
  governance DIR [--protection sign|encrypt] [--domain N]
      governance.xml and governance.p7s (signed by the permissions CA). --protection: the data
      of every startrack topic is signed (default) or encrypted (AES-GCM); discovery and
      liveliness are always encrypted, every topic is read and write access controlled.
  identity DIR NAME --role startrackd|engineer|navigation|monitor [--days N]
                    [--startdate YYYYMMDDHHMMSSZ --enddate YYYYMMDDHHMMSSZ]
                    [--rogue]
      identities/NAME/: key.pem (mode 0600), cert.pem (signed by the identity CA, CN=NAME),
      permissions.xml and permissions.p7s (the grants of the role, signed by the permissions
      CA; valid as long as the certificate), security.yaml (the six files, for
      `startrackd` dds.security_file and `startrack --security`). --startdate/--enddate give
      the certificate's validity explicitly (in the past: an expired identity, for tests;
      its permissions are then valid from now for --days).
      --rogue: permissions (and a copy of the governance) signed by a permissions CA nobody
      trusts (DIR/rogue/, made when missing), named in security.yaml: the participant starts,
      every other one refuses its permissions (tests).
  tamper DIR NAME
      identities/NAME/permissions-tampered.p7s: NAME's signed permissions with the signed
      text changed afterwards (default DENY made ALLOW); the signature no longer verifies.
      For tests.

Options:
  --sensor ID        a startrackd sensor id (repeatable), [A-Za-z0-9_-]{1,32}
  --protection P     sign | encrypt (default sign)
  --days N           validity of certificates and permissions, days (default 365)
  --domain N         the DDS domain id the grants are for (default: 0..230, all)
  -h, --help         this help
EOF
}

die() {
  echo "make-security.sh: error: $*" >&2
  exit 2
}

[[ $# -ge 1 ]] || { usage >&2; exit 2; }
case "$1" in -h | --help) usage; exit 0 ;; esac
command="$1"
shift
[[ $# -ge 1 ]] || die "$command: the output directory is missing (see --help)"
dir="$1"
shift

sensors=()
protection=sign
days=365
domain=""
role=""
startdate=""
enddate=""
rogue=0
name=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --sensor) sensors+=("${2:?--sensor needs a value}"); shift 2 ;;
    --protection) protection="${2:?--protection needs a value}"; shift 2 ;;
    --days) days="${2:?--days needs a value}"; shift 2 ;;
    --domain) domain="${2:?--domain needs a value}"; shift 2 ;;
    --role) role="${2:?--role needs a value}"; shift 2 ;;
    --startdate) startdate="${2:?--startdate needs a value}"; shift 2 ;;
    --enddate) enddate="${2:?--enddate needs a value}"; shift 2 ;;
    --rogue) rogue=1; shift ;;
    -h | --help) usage; exit 0 ;;
    -*) die "unknown option '$1' (see --help)" ;;
    *)
      [[ -z "$name" ]] || die "unexpected argument '$1' (see --help)"
      name="$1"
      shift
      ;;
  esac
done
case "$protection" in sign) kind=SIGN ;; encrypt) kind=ENCRYPT ;;
  *) die "--protection '$protection' is not sign or encrypt" ;; esac
[[ "$days" =~ ^[0-9]+$ && "$days" -ge 1 ]] || die "--days '$days' is not a whole number >= 1"
if [[ -n "$domain" ]]; then
  [[ "$domain" =~ ^[0-9]+$ && "$domain" -le 230 ]] || die "--domain '$domain' is not in 0..230"
  domains_xml="<domains><id>$domain</id></domains>"
else
  domains_xml="<domains><id_range><min>0</min><max>230</max></id_range></domains>"
fi
command -v openssl >/dev/null || die "openssl is not installed"

# The topics (idl/startrack.idl, adapters/dds/topic_traits.hpp); startrack/BaseAttitude is
# the base attitude from the navigation system's INS (base_attitude.from_dds).
T_ATT=startrack/Attitude
T_HEALTH=startrack/SensorHealth
T_REQ=startrack/CalibrationRequest
T_STATUS=startrack/CalibrationStatus
T_POS=startrack/ShipPosition
T_BASE=startrack/BaseAttitude
ALL_TOPICS=("$T_ATT" "$T_HEALTH" "$T_REQ" "$T_STATUS" "$T_POS" "$T_BASE")
SUBJECT_PREFIX="/C=NL/O=startrack"
SUBJECT_PREFIX_XML="C=NL,O=startrack"

# The openssl ca database and configuration of the identity CA (`openssl ca` takes explicit
# start and end dates, which tests use for an expired certificate).
ca_config() {
  local ca="$1"
  cat >"$ca/openssl-ca.cnf" <<EOF
[ ca ]
default_ca = startrack_ca
[ startrack_ca ]
dir = $ca
database = \$dir/index.txt
serial = \$dir/serial
new_certs_dir = \$dir/issued
certificate = \$dir/identity_ca.pem
private_key = \$dir/identity_ca.key
default_md = sha256
policy = policy_any
unique_subject = no
copy_extensions = none
x509_extensions = identity_ext
[ policy_any ]
countryName = optional
organizationName = optional
commonName = supplied
[ identity_ext ]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyAgreement
subjectKeyIdentifier = hash
authorityKeyIdentifier = keyid
EOF
}

make_ca_pair() {  # DIR BASENAME CN
  local d="$1" base="$2" cn="$3"
  if [[ ! -f "$d/$base.key" ]]; then
    (umask 077 && openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 \
      -out "$d/$base.key" 2>/dev/null)
  fi
  if [[ ! -f "$d/$base.pem" ]]; then
    openssl req -new -x509 -sha256 -days 3650 -key "$d/$base.key" \
      -subj "$SUBJECT_PREFIX/CN=$cn" -out "$d/$base.pem" \
      -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature"
    echo "made $d/$base.pem"
  fi
}

cmd_ca() {
  local ca="$dir/ca"
  mkdir -p "$ca/issued"
  chmod 0700 "$ca"
  make_ca_pair "$ca" identity_ca "startrack identity CA"
  make_ca_pair "$ca" permissions_ca "startrack permissions CA"
  [[ -f "$ca/index.txt" ]] || : >"$ca/index.txt"
  [[ -f "$ca/serial" ]] || openssl rand -hex 8 >"$ca/serial"
  ca_config "$ca"
}

# A permissions CA nobody trusts, and the governance signed by it (tests).
make_rogue() {
  local r="$dir/rogue"
  mkdir -p "$r"
  chmod 0700 "$r"
  make_ca_pair "$r" permissions_ca "rogue permissions CA"
  [[ -f "$r/governance.p7s" ]] || smime_sign "$dir/governance.xml" "$r/governance.p7s" "$r"
}

smime_sign() {  # IN OUT CADIR
  openssl smime -sign -text -in "$1" -out "$2" -signer "$3/permissions_ca.pem" \
    -inkey "$3/permissions_ca.key"
}

topic_rule() {  # TOPIC
  cat <<EOF
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$kind</metadata_protection_kind>
          <data_protection_kind>$kind</data_protection_kind>
        </topic_rule>
EOF
}

cmd_governance() {
  [[ -f "$dir/ca/permissions_ca.pem" ]] || die "governance: $dir/ca/permissions_ca.pem is missing (run 'ca' first)"
  local xml="$dir/governance.xml"
  if [[ ! -f "$xml" ]]; then
    {
      cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- startrack DDS Security governance (deploy/security/make-security.sh; protection: $protection).
     Only authenticated participants join; every topic is read and write access controlled
     (who may write what is in each identity's permissions); discovery and liveliness are
     encrypted, topic data and submessages are ${kind}ed. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      $domains_xml
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
EOF
      for t in "${ALL_TOPICS[@]}"; do topic_rule "$t"; done
      topic_rule "*"
      cat <<EOF
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
    } >"$xml"
    echo "made $xml"
  fi
  if [[ ! -f "$dir/governance.p7s" || "$xml" -nt "$dir/governance.p7s" ]]; then
    smime_sign "$xml" "$dir/governance.p7s" "$dir/ca"
    echo "made $dir/governance.p7s"
  fi
}

# The grants of a role: what it may publish, what it may subscribe to.
role_publish() {
  case "$1" in
    startrackd) echo "$T_ATT $T_HEALTH $T_STATUS" ;;
    engineer) echo "$T_REQ" ;;
    navigation) echo "$T_POS $T_BASE" ;;
    monitor) echo "" ;;
  esac
}
role_subscribe() {
  case "$1" in
    # Attitude and SensorHealth too: at start the daemon looks for another publisher of its
    # sensor id.
    startrackd) echo "$T_REQ $T_POS $T_BASE $T_ATT $T_HEALTH" ;;
    engineer) echo "$T_STATUS $T_ATT $T_HEALTH" ;;
    navigation) echo "$T_ATT $T_HEALTH $T_STATUS" ;;
    monitor) echo "$T_ATT $T_HEALTH $T_STATUS" ;;
  esac
}

topics_xml() {  # publish|subscribe TOPICS...
  local kind_tag="$1"
  shift
  [[ $# -gt 0 ]] || return 0
  echo "        <$kind_tag>"
  echo "          <topics>"
  for t in "$@"; do echo "            <topic>$t</topic>"; done
  echo "          </topics>"
  echo "        </$kind_tag>"
}

# XML dateTime (UTC) of a certificate's notBefore / notAfter.
cert_date() {  # CERT startdate|enddate
  local text
  text=$(openssl x509 -in "$1" -noout "-$2" | cut -d= -f2-)
  date -u -d "$text" +%Y-%m-%dT%H:%M:%S
}

permissions_xml() {  # NAME ROLE CERT
  local n="$1" r="$2" cert="$3" not_before not_after
  if [[ -n "$startdate" ]]; then
    # A certificate of explicit dates (a test's expired one): the permissions are valid now,
    # so that only the certificate is at fault.
    not_before=$(date -u -d "-1 hour" +%Y-%m-%dT%H:%M:%S)
    not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)
  else
    not_before=$(cert_date "$cert" startdate)
    not_after=$(cert_date "$cert" enddate)
  fi
  # shellcheck disable=SC2046
  cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- startrack DDS Security permissions of $n (role $r; deploy/security/make-security.sh). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$n">
      <subject_name>$SUBJECT_PREFIX_XML,CN=$n</subject_name>
      <validity>
        <not_before>$not_before</not_before>
        <not_after>$not_after</not_after>
      </validity>
      <allow_rule>
        $domains_xml
$(topics_xml publish $(role_publish "$r"))
$(topics_xml subscribe $(role_subscribe "$r"))
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
}

cmd_identity() {
  [[ -n "$name" ]] || die "identity: the identity NAME is missing (see --help)"
  [[ "$name" =~ ^[A-Za-z0-9_-]{1,64}$ ]] || die "identity: NAME '$name' must be 1 to 64 of A-Z a-z 0-9 _ -"
  case "$role" in startrackd | engineer | navigation | monitor) ;;
    "") die "identity $name: --role is missing (startrackd, engineer, navigation or monitor)" ;;
    *) die "identity $name: --role '$role' is not startrackd, engineer, navigation or monitor" ;;
  esac
  local ca="$dir/ca" id="$dir/identities/$name"
  [[ -f "$ca/identity_ca.pem" ]] || die "identity: $ca/identity_ca.pem is missing (run 'ca' first)"
  local pca="$ca" gov="$dir/governance.p7s"
  [[ -f "$gov" ]] || die "identity: $gov is missing (run 'governance' first)"
  if [[ "$rogue" == 1 ]]; then
    make_rogue
    pca="$dir/rogue" gov="$dir/rogue/governance.p7s"
  fi
  mkdir -p "$id"
  if [[ ! -f "$id/key.pem" ]]; then
    (umask 077 && openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 \
      -out "$id/key.pem" 2>/dev/null)
  fi
  chmod 0600 "$id/key.pem"
  if [[ ! -f "$id/cert.pem" ]]; then
    openssl req -new -sha256 -key "$id/key.pem" -subj "$SUBJECT_PREFIX/CN=$name" -out "$id/cert.csr"
    local validity=(-days "$days")
    if [[ -n "$startdate" || -n "$enddate" ]]; then
      [[ -n "$startdate" && -n "$enddate" ]] || die "identity $name: give both --startdate and --enddate"
      validity=(-startdate "$startdate" -enddate "$enddate")
    fi
    openssl ca -batch -notext -config "$ca/openssl-ca.cnf" "${validity[@]}" \
      -in "$id/cert.csr" -out "$id/cert.pem" 2>/dev/null ||
      die "identity $name: openssl ca could not sign $id/cert.csr"
    rm -f "$id/cert.csr"
    echo "made $id/cert.pem ($(openssl x509 -in "$id/cert.pem" -noout -enddate))"
  fi
  if [[ ! -f "$id/permissions.xml" ]]; then
    permissions_xml "$name" "$role" "$id/cert.pem" >"$id/permissions.xml"
  fi
  if [[ ! -f "$id/permissions.p7s" || "$id/permissions.xml" -nt "$id/permissions.p7s" ]]; then
    smime_sign "$id/permissions.xml" "$id/permissions.p7s" "$pca"
    echo "made $id/permissions.p7s"
  fi
  local rel pca_rel gov_rel
  rel=$(realpath --relative-to="$id" "$dir")
  pca_rel=$(realpath --relative-to="$id" "$pca")
  gov_rel=$(realpath --relative-to="$id" "$gov")
  cat >"$id/security.yaml" <<EOF
# DDS Security identity $name (role $role): the files, relative to this file's folder.
identity_ca: $rel/ca/identity_ca.pem
identity_certificate: cert.pem
private_key: key.pem
permissions_ca: $pca_rel/permissions_ca.pem
governance: $gov_rel
permissions: permissions.p7s
EOF
}

cmd_tamper() {
  [[ -n "$name" ]] || die "tamper: the identity NAME is missing"
  local id="$dir/identities/$name"
  [[ -f "$id/permissions.p7s" ]] || die "tamper: $id/permissions.p7s is missing"
  # The signed text is in the clear in the S/MIME file (multipart/signed): its default
  # changed from DENY to ALLOW after signing; the signature no longer matches.
  sed "s|<default>DENY</default>|<default>ALLOW</default>|" "$id/permissions.p7s" \
    >"$id/permissions-tampered.p7s"
  cmp -s "$id/permissions.p7s" "$id/permissions-tampered.p7s" && die "tamper: nothing changed"
  echo "made $id/permissions-tampered.p7s"
}

cmd_all() {
  [[ ${#sensors[@]} -gt 0 ]] || sensors=(startrack)
  cmd_ca
  cmd_governance
  for s in "${sensors[@]}"; do
    [[ "$s" =~ ^[A-Za-z0-9_-]{1,32}$ ]] || die "--sensor '$s' must be 1 to 32 of A-Z a-z 0-9 _ -"
    name="startrackd-$s" role=startrackd cmd_identity
  done
  name=engineer role=engineer cmd_identity
  name=navigation role=navigation cmd_identity
  name=monitor role=monitor cmd_identity
}

mkdir -p "$dir"
dir=$(realpath "$dir")
case "$command" in
  all) cmd_all ;;
  ca) cmd_ca ;;
  governance) cmd_governance ;;
  identity) cmd_identity ;;
  tamper) cmd_tamper ;;
  *) die "unknown command '$command' (see --help)" ;;
esac
