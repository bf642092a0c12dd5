#!/usr/bin/env bash
# Makes TEST credentials for DDS Security (OMG DDS Security 1.1 builtin plugins, Cyclone DDS):
#   identity_ca.{key,pem}       CA that signs participant identity certificates
#   permissions_ca.{key,pem}    CA that signs the governance and permissions documents
#   governance.xml / .p7s       domain rules: no unauthenticated participants, access control and
#                               encryption on every topic, signed with openssl smime
#   <name>.{key,pem}            a participant identity per name, signed by identity_ca
#   <name>_permissions.xml/.p7s what <name> may publish/subscribe (all topics of DOMAINS), signed;
#                               only the controllers (env DDS_CONTROLLERS, default "controller")
#                               may publish commands (rt/slamadapt/commands, rt/*/slamadapt/commands)
#   rogue_ca.{key,pem}, rogue.{key,pem}, rogue_{governance,permissions}.p7s  a participant whose
#                               CA is not trusted (valid locally; for negative tests)
#
# Usage: scripts/make-dds-security.sh OUT_DIR [DOMAIN_MIN DOMAIN_MAX] [NAME...]
#        default domains 0..230 (Cyclone 0.10 refuses a governance range beyond 230: "Can not parse
#        governance file"), default names: runtime monitor controller
# Keys are unencrypted ECDSA P-256 and certificates are valid for 1 year: for tests and
# bring-up only. See docs/dds-security.md for the production checklist.
set -euo pipefail

out=${1:?usage: make-dds-security.sh OUT_DIR [DOMAIN_MIN DOMAIN_MAX] [NAME...]}
shift
dmin=0
dmax=230
if [[ $# -ge 2 && $1 =~ ^[0-9]+$ && $2 =~ ^[0-9]+$ ]]; then
  dmin=$1
  dmax=$2
  shift 2
fi
names=("$@")
[[ ${#names[@]} -gt 0 ]] || names=(runtime monitor controller)
controllers=" ${DDS_CONTROLLERS:-controller} "
if (( dmin > dmax || dmax > 230 )); then
  echo "make-dds-security.sh: domains ${dmin}..${dmax}: need DOMAIN_MIN <= DOMAIN_MAX <= 230" \
       "(Cyclone DDS 0.10 refuses governance ranges beyond 230)" >&2
  exit 2
fi

command -v openssl >/dev/null || { echo "make-dds-security.sh: openssl not found" >&2; exit 1; }
mkdir -p "$out"
cd "$out"

days=365
now=$(date -u +%Y-%m-%dT%H:%M:%S)
until=$(date -u -d "+${days} days" +%Y-%m-%dT%H:%M:%S)

make_ca() {  # name subject
  openssl ecparam -name prime256v1 -genkey -noout -out "$1.key"
  openssl req -x509 -new -key "$1.key" -sha256 -days "$days" -subj "$2" -out "$1.pem" 2>/dev/null
}
make_identity() {  # name subject ca
  openssl ecparam -name prime256v1 -genkey -noout -out "$1.key"
  openssl req -new -key "$1.key" -subj "$2" -out "$1.csr" 2>/dev/null
  openssl x509 -req -in "$1.csr" -CA "$3.pem" -CAkey "$3.key" -CAcreateserial -sha256 \
    -days "$days" -out "$1.pem" 2>/dev/null
  rm -f "$1.csr"
}
sign() {  # xml p7s
  openssl smime -sign -in "$1" -text -out "$2" -signer permissions_ca.pem -inkey permissions_ca.key
}

make_ca identity_ca "/C=NL/O=slamadapt test/CN=slamadapt identity CA"
make_ca permissions_ca "/C=NL/O=slamadapt test/CN=slamadapt permissions CA"
make_ca rogue_ca "/C=NL/O=somebody else/CN=untrusted CA"
make_identity rogue "/C=NL/O=somebody else/CN=rogue" rogue_ca

cat > governance.xml <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>${dmin}</min><max>${dmax}</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>false</enable_liveliness_protection>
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
sign governance.xml governance.p7s

for name in "${names[@]}"; do
  subject="/C=NL/O=slamadapt test/CN=${name}"
  make_identity "$name" "$subject" identity_ca
  # Everybody may subscribe to everything and publish everything else; only a controller may
  # publish commands. Cyclone takes the first rule that matches the check (topic, reader, writer):
  # subscribe first (a deny rule first would also deny creating the commands topic, so the
  # runtime could not read commands), then the deny of publishing commands, then publish.
  deny_commands=""
  if [[ $controllers != *" ${name} "* ]]; then
    deny_commands="      <deny_rule>
        <domains><id_range><min>${dmin}</min><max>${dmax}</max></id_range></domains>
        <publish><topics><topic>rt/slamadapt/commands</topic><topic>rt/*/slamadapt/commands</topic></topics></publish>
      </deny_rule>"
  fi
  cat > "${name}_permissions.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="${name}_grant">
      <subject_name>C=NL,O=slamadapt test,CN=${name}</subject_name>
      <validity><not_before>${now}</not_before><not_after>${until}</not_after></validity>
      <allow_rule>
        <domains><id_range><min>${dmin}</min><max>${dmax}</max></id_range></domains>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
${deny_commands}
      <allow_rule>
        <domains><id_range><min>${dmin}</min><max>${dmax}</max></id_range></domains>
        <publish><topics><topic>*</topic></topics></publish>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  sign "${name}_permissions.xml" "${name}_permissions.p7s"
done
# The untrusted participant's own world: its CA also signs its governance and permissions, so it is
# valid locally (it can create a participant) but fails authentication against identity_ca.
cp governance.xml rogue_governance.xml
cat > rogue_permissions.xml <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="rogue_grant">
      <subject_name>C=NL,O=somebody else,CN=rogue</subject_name>
      <validity><not_before>${now}</not_before><not_after>${until}</not_after></validity>
      <allow_rule>
        <domains><id_range><min>${dmin}</min><max>${dmax}</max></id_range></domains>
        <publish><topics><topic>*</topic></topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
for doc in rogue_governance rogue_permissions; do
  openssl smime -sign -in "$doc.xml" -text -out "$doc.p7s" -signer rogue_ca.pem -inkey rogue_ca.key
done
rm -f ./*.srl
echo "make-dds-security.sh: credentials for ${names[*]} (domains ${dmin}..${dmax}; commands:${controllers% }) in $(pwd)"
