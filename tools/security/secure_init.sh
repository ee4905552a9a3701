#!/usr/bin/env bash
# secure_init.sh: the DDS Security set-up of flexarm-ilc (called as `tools/lab secure-init`).
#
#   tools/security/secure_init.sh [--dir DIR] [--force]
#
# Creates in DIR (default build/security) with openssl:
#   ca.cert.pem, ca.key.pem          one EC prime256v1 CA: the identity CA and the permissions
#                                    CA of every participant
#   identities/<name>.cert.pem       one identity per service (plant, estimator, controller,
#   identities/<name>.key.pem        learner, recorder, supervisor, identifier) and one for
#                                    monitors and tests (monitor), each signed by the CA,
#                                    subject "CN=flexarm-<name>,O=flexarm-ilc"
#   governance.xml, governance.smime the domain rules: no unauthenticated participant, join
#                                    access control, discovery, liveliness and RTPS protection,
#                                    every topic read/write access-controlled and its data and
#                                    metadata encrypted (AES-GCM)
#   permissions/<name>.xml, .smime   what each identity may publish (only its own topics: only
#                                    the controller (and the identifier, which drives the
#                                    identification trial) writes flexarm/command, only the
#                                    learner flexarm/ilc_input) and subscribe to; monitor:
#                                    subscribe only
# The .smime files are the XML signed with the CA's key (openssl smime -sign -text), the form
# Fast DDS's builtin.Access-Permissions plugin reads. An existing DIR is left as it is unless
# --force is given (then it is created anew); an existing DIR whose permissions lack a topic of
# this version is refused with exit status 3. Exit status 0, or 1 (3) with a message.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
DIR="$ROOT/build/security"
FORCE=0
while [ $# -gt 0 ]; do
  case "$1" in
    --dir) DIR="${2:?--dir needs a directory}"; shift 2 ;;
    --force) FORCE=1; shift ;;
    -h|--help) sed -n '2,24p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "secure-init: unknown option '$1'" >&2; exit 1 ;;
  esac
done

command -v openssl >/dev/null || { echo "secure-init: openssl is not installed" >&2; exit 1; }

# Topics (services/dds/topics.hpp). Each service publishes its own and reads what it uses.
declare -A PUBLISH SUBSCRIBE
PUBLISH[plant]="flexarm/sensor flexarm/plant_trial flexarm/trial_state flexarm/plant_diagnostics flexarm/status"
SUBSCRIBE[plant]="flexarm/command flexarm/trial_control"
PUBLISH[estimator]="flexarm/arm_estimate flexarm/estimate_trial flexarm/status"
SUBSCRIBE[estimator]="flexarm/sensor flexarm/plant_trial flexarm/trial_control"
PUBLISH[controller]="flexarm/command flexarm/command_trial flexarm/status"
SUBSCRIBE[controller]="flexarm/sensor flexarm/ilc_input flexarm/trial_control"
PUBLISH[learner]="flexarm/ilc_input flexarm/status"
SUBSCRIBE[learner]="flexarm/plant_trial flexarm/estimate_trial flexarm/trial_control"
# The identifier drives the identification trial (trial -1) before the learning trials: it
# sends that trial's control and its PRBS commands (and their record), so it too may write
# flexarm/command and flexarm/command_trial.
PUBLISH[identifier]="flexarm/command flexarm/command_trial flexarm/trial_control flexarm/status"
SUBSCRIBE[identifier]="flexarm/sensor flexarm/plant_trial flexarm/trial_state flexarm/status"
PUBLISH[supervisor]="flexarm/trial_control flexarm/status"
SUBSCRIBE[supervisor]="flexarm/status flexarm/trial_state flexarm/plant_trial flexarm/estimate_trial flexarm/plant_diagnostics flexarm/ilc_input"
ALL="flexarm/sensor flexarm/command flexarm/arm_estimate flexarm/ilc_input flexarm/plant_trial flexarm/estimate_trial flexarm/command_trial flexarm/trial_control flexarm/trial_state flexarm/status flexarm/plant_diagnostics"
PUBLISH[recorder]="flexarm/status"
SUBSCRIBE[recorder]="$ALL"
PUBLISH[monitor]=""

if [ -f "$DIR/governance.smime" ] && [ "$FORCE" -eq 0 ]; then
  # Made by an older version, before a topic was added? The recorder reads every topic.
  missing=""
  for topic in $ALL; do
    grep -qF "<topic>$topic</topic>" "$DIR/permissions/recorder.smime" 2>/dev/null ||
      missing="$missing $topic"
  done
  if [ -n "$missing" ]; then
    echo "secure-init: $DIR was made for fewer topics (no permissions for:$missing); create it anew with --force" >&2
    exit 3
  fi
  echo "secure-init: $DIR exists (use --force to create it anew)"
  exit 0
fi
rm -rf "$DIR"
mkdir -p "$DIR/identities" "$DIR/permissions"
umask 077

ORG="flexarm-ilc"
DAYS=3650
NOT_BEFORE="$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)"
NOT_AFTER="$(date -u -d "+$DAYS days" +%Y-%m-%dT%H:%M:%S)"

quiet() { "$@" >/dev/null 2>"$DIR/.openssl.err" || { cat "$DIR/.openssl.err" >&2; exit 1; }; }

# The CA (self-signed, CA:TRUE).
quiet openssl ecparam -name prime256v1 -genkey -noout -out "$DIR/ca.key.pem"
quiet openssl req -new -x509 -sha256 -days "$DAYS" -key "$DIR/ca.key.pem" \
  -subj "/O=$ORG/CN=$ORG CA" -out "$DIR/ca.cert.pem"

SUBSCRIBE[monitor]="$ALL"

topics_xml() {
  local kind="$1"; shift
  [ $# -eq 0 ] && return 0
  printf '        <%s>\n          <topics>\n' "$kind"
  for t in "$@"; do printf '            <topic>%s</topic>\n' "$t"; done
  printf '          </topics>\n        </%s>\n' "$kind"
}

sign() {  # sign FILE.xml -> FILE.smime
  quiet openssl smime -sign -text -in "$1" -out "${1%.xml}.smime" \
    -signer "$DIR/ca.cert.pem" -inkey "$DIR/ca.key.pem"
}

cat > "$DIR/governance.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>0</min><max>232</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
sign "$DIR/governance.xml"

for name in plant estimator controller learner recorder supervisor identifier monitor; do
  key="$DIR/identities/$name.key.pem"
  cert="$DIR/identities/$name.cert.pem"
  openssl ecparam -name prime256v1 -genkey -noout 2>"$DIR/.openssl.err" |
    openssl pkcs8 -topk8 -nocrypt -out "$key" 2>>"$DIR/.openssl.err" ||
    { cat "$DIR/.openssl.err" >&2; exit 1; }
  quiet openssl req -new -sha256 -key "$key" -subj "/O=$ORG/CN=flexarm-$name" -out "$DIR/.req.pem"
  quiet openssl x509 -req -sha256 -days "$DAYS" -in "$DIR/.req.pem" -CA "$DIR/ca.cert.pem" \
    -CAkey "$DIR/ca.key.pem" -CAcreateserial -CAserial "$DIR/.ca.srl" -out "$cert"
  # The subject exactly as the certificate carries it (RFC 2253 order).
  subject="$(openssl x509 -in "$cert" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')"
  # shellcheck disable=SC2086
  {
    cat <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <permissions>
    <grant name="flexarm_$name">
      <subject_name>$subject</subject_name>
      <validity>
        <not_before>$NOT_BEFORE</not_before>
        <not_after>$NOT_AFTER</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>0</min><max>232</max></id_range>
        </domains>
XML
    topics_xml publish ${PUBLISH[$name]}
    topics_xml subscribe ${SUBSCRIBE[$name]}
    cat <<XML
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  } > "$DIR/permissions/$name.xml"
  sign "$DIR/permissions/$name.xml"
done
rm -f "$DIR/.req.pem" "$DIR/.ca.srl" "$DIR/.openssl.err"
chmod -R go-rwx "$DIR"
echo "secure-init: CA, 8 identities, governance and permissions in $DIR"
