#!/usr/bin/env bash
# The DDS Security identities of one campaign (docs/deploy.md, section 5).
#
#   deploy/security/make-certs.sh DIR WORKER...
#
# Makes in DIR a campaign CA (an identity CA and a permissions CA, their keys
# DIR/*-ca.key stay in DIR), the governance (no unauthenticated participant;
# discovery, liveliness, messages and data encrypted; read and write access
# control on every topic) and one identity directory per role:
#   DIR/coordinator/   the coordinator: publishes job batches into the workers'
#                      job partitions, reads status and results of every worker
#   DIR/WORKER/        a worker identity (one per host; all workers of a host
#                      share it): reads job batches only in its own partitions
#                      cafarm[.farm.F].jobs.WORKER.*, publishes its status and
#                      results only into cafarm[.farm.F].workers.WORKER
# Each identity directory holds everything its process needs and nothing of
# another identity: name, identity.pem, identity.key, identity-ca.pem,
# permissions-ca.pem, governance.p7s and permissions.p7s (its own grant, signed
# by the permissions CA). Give it to cafarm with --security DIR/NAME; copy each
# host only its own directory (cafarm worker --security /etc/cafarm/identity).
# Running it again adds identities and keeps the existing ones and the CA.
# WORKER: 1 to 40 of A-Z a-z 0-9 _ - (a worker's id is WORKER.<suffix>).
set -euo pipefail
usage="usage: make-certs.sh DIR WORKER..."
dir=${1:?$usage}
shift
[ $# -ge 1 ] || { echo "make-certs.sh: error: give at least one WORKER identity ($usage)" >&2; exit 2; }
for name in "$@"; do
  if ! [[ $name =~ ^[A-Za-z0-9_-]{1,40}$ ]]; then
    echo "make-certs.sh: error: WORKER \"$name\": allowed 1 to 40 characters of A-Z a-z 0-9 _ -" >&2; exit 2
  fi
  if [ "$name" = coordinator ]; then
    echo "make-certs.sh: error: WORKER \"coordinator\": the name of the coordinator identity, made anyway" >&2; exit 2
  fi
done
umask 077   # private keys and the CA keys: readable by their owner only
mkdir -p "$dir"
dir=$(readlink -f "$dir")
cd "$dir"
days=3650
# Grants start a day back, so hosts whose clocks lag a little accept them.
not_before=$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)

for ca in identity permissions; do
  if [ ! -f "$ca-ca.pem" ]; then
    openssl req -x509 -newkey rsa:2048 -nodes -sha256 -days $days -keyout "$ca-ca.key" -out "$ca-ca.pem" \
      -subj "/O=cafarm/CN=cafarm $ca CA $(date -u +%Y%m%dT%H%M%S)-$RANDOM" 2>/dev/null
  fi
done

sign() { openssl smime -sign -text -in "$1" -out "$2" -signer permissions-ca.pem -inkey permissions-ca.key; }

cat > governance.xml <<'XML'
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>230</max></id_range></domains>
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
[ -f governance.p7s ] || sign governance.xml governance.p7s

# The rules of one role, between <allow_rule> and </allow_rule>. Partitions
# come in two forms: the shared farm (cafarm.*) and named farms
# (cafarm.farm.F.*, cafarm --farm F); identity names have no '.', so a pattern
# of one identity never matches a partition of another.
coordinator_rules() {
  cat <<XML
        <publish>
          <topics><topic>cafarm_JobBatch</topic></topics>
          <partitions><partition>cafarm.jobs.*</partition><partition>cafarm.farm.*.jobs.*</partition></partitions>
        </publish>
        <subscribe>
          <topics><topic>cafarm_WorkerStatus</topic><topic>cafarm_ResultBatch</topic></topics>
          <partitions><partition>cafarm.workers.*</partition><partition>cafarm.farm.*.workers.*</partition></partitions>
        </subscribe>
XML
}
worker_rules() {
  cat <<XML
        <publish>
          <topics><topic>cafarm_WorkerStatus</topic><topic>cafarm_ResultBatch</topic></topics>
          <partitions><partition>cafarm.workers.$1</partition><partition>cafarm.farm.*.workers.$1</partition></partitions>
        </publish>
        <subscribe>
          <topics><topic>cafarm_JobBatch</topic></topics>
          <partitions><partition>cafarm.jobs.$1.*</partition><partition>cafarm.farm.*.jobs.$1.*</partition></partitions>
        </subscribe>
XML
}

for name in coordinator "$@"; do
  [ -f "$name/identity.pem" ] && continue
  mkdir -p "$name"
  openssl req -newkey rsa:2048 -nodes -sha256 -keyout "$name/identity.key" -out "$name/identity.csr" \
    -subj "/O=cafarm/CN=$name" 2>/dev/null
  openssl x509 -req -in "$name/identity.csr" -CA identity-ca.pem -CAkey identity-ca.key -CAcreateserial -days $days \
    -sha256 -out "$name/identity.pem" 2>/dev/null
  rm -f "$name/identity.csr"
  # The access-control plugin compares the grant's subject with the certificate's DN in RFC 2253 order.
  subject=$(openssl x509 -in "$name/identity.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
  if [ "$name" = coordinator ]; then rules=$(coordinator_rules); else rules=$(worker_rules "$name"); fi
  cat > "$name/permissions.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="$name">
      <subject_name>$subject</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
$rules
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  sign "$name/permissions.xml" "$name/permissions.p7s"
  rm -f "$name/permissions.xml"
  cp identity-ca.pem permissions-ca.pem governance.p7s "$name/"
  echo "$name" > "$name/name"
done
echo "make-certs.sh: identities coordinator $* in $dir (give cafarm --security $dir/NAME)" >&2
