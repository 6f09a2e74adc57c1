#!/usr/bin/env bash
# Makes the DDS Security material of an exo site with openssl (docs/security.md):
#
#   deploy/security/make_security.sh --out DIR [--domain N] [--days N]
#                                    [--realtime-protection NONE|SIGN]
#                                    [--expired NAME] [--foreign NAME]
#
#   DIR/ca.key, ca.pem                 the site's certificate authority (EC P-256), which signs
#                                      the identities, the governance and the permissions
#   DIR/<service>.key, <service>.pem   one identity per executable, subject CN=<service>,O=exo
#   DIR/governance.xml, .p7s           the domain's rules, signed: no unauthenticated
#                                      participant, join access control, discovery and
#                                      liveliness encrypted; the learner's topics (Policy,
#                                      IntentModel, CycleRecord) encrypted; every topic
#                                      with read and write access control
#   DIR/permissions_<service>.xml,.p7s what each executable may publish and subscribe, signed
#   DIR/profile_<service>.xml          a Fast DDS profile (is_default_profile) with the
#                                      security properties: FASTRTPS_DEFAULT_PROFILES_FILE=it
#
#   --domain N      the domain the permissions grant [every domain, 0-232]
#   --days N        validity of the identities and the permissions [3650]
#   --realtime-protection NONE|SIGN   the metadata protection of the other topics (the
#                   real-time ones and ServiceStatus) [NONE]. SIGN authenticates every
#                   submessage; on this 2-core machine it made the loop's JointCommand latency
#                   100-190 times longer (docs/security.md "The cost on the real-time path")
#   --expired NAME  an extra identity NAME whose certificate expired yesterday (for tests)
#   --foreign NAME  an extra identity NAME signed by another CA (for tests)
#
# Who may write what (the permissions; everything else is denied):
#   exo_can_io      publishes SensorFrame;   subscribes JointCommand
#   exo_gait_phase  publishes GaitPhase, IntentEstimate;  subscribes SensorFrame, IntentModel
#   exo_trajectory  publishes DesiredTrajectory, CycleRecord;
#                   subscribes SensorFrame, GaitPhase, IntentEstimate, Policy
#   exo_impedance   publishes JointCommand;  subscribes SensorFrame, DesiredTrajectory
#   exo_learner     publishes Policy, IntentModel;  subscribes CycleRecord
#   exo_sim         (CAN only)
#   exo_monitor, exo_record   subscribe to every topic, publish nothing else
#   exo_replay      publishes every topic but JointCommand
# and every one publishes and subscribes ServiceStatus.
# Exit code 2 on a bad argument, 1 when openssl fails.
set -euo pipefail

fail() { echo "make_security.sh: $*" >&2; exit 2; }
OUT="" DOMAIN="" DAYS=3650 EXPIRED="" FOREIGN="" RT_PROTECTION=NONE
while (($#)); do
  case "$1" in
    --out) OUT=${2:-}; shift 2 ;;
    --domain) DOMAIN=${2:-}; shift 2 ;;
    --days) DAYS=${2:-}; shift 2 ;;
    --realtime-protection) RT_PROTECTION=${2:-}; shift 2 ;;
    --expired) EXPIRED=${2:-}; shift 2 ;;
    --foreign) FOREIGN=${2:-}; shift 2 ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) fail "unknown argument '$1' (see --help)" ;;
  esac
done
[[ -n $OUT ]] || fail "--out DIR is required"
[[ -z $DOMAIN || ($DOMAIN =~ ^[0-9]+$ && $DOMAIN -le 232) ]] || fail "--domain: '$DOMAIN' is not in [0, 232]"
[[ $DAYS =~ ^[0-9]+$ && $DAYS -ge 1 ]] || fail "--days: '$DAYS' is not a whole number of days >= 1"
[[ $RT_PROTECTION == NONE || $RT_PROTECTION == SIGN ]] ||
  fail "--realtime-protection: '$RT_PROTECTION' is not NONE or SIGN"
for n in "$EXPIRED" "$FOREIGN"; do
  [[ -z $n || $n =~ ^[a-z_][a-z0-9_]*$ ]] || fail "identity name '$n' is not [a-z_][a-z0-9_]*"
done
command -v openssl >/dev/null || { echo "make_security.sh: no openssl (apt-get install openssl)" >&2; exit 1; }

mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
cd "$OUT"
T=exo/
declare -A PUB SUB
PUB[exo_can_io]="${T}SensorFrame";                      SUB[exo_can_io]="${T}JointCommand"
PUB[exo_gait_phase]="${T}GaitPhase ${T}IntentEstimate"; SUB[exo_gait_phase]="${T}SensorFrame ${T}IntentModel"
PUB[exo_trajectory]="${T}DesiredTrajectory ${T}CycleRecord"
SUB[exo_trajectory]="${T}SensorFrame ${T}GaitPhase ${T}IntentEstimate ${T}Policy"
PUB[exo_impedance]="${T}JointCommand";                  SUB[exo_impedance]="${T}SensorFrame ${T}DesiredTrajectory"
PUB[exo_learner]="${T}Policy ${T}IntentModel";          SUB[exo_learner]="${T}CycleRecord"
PUB[exo_sim]="";                                        SUB[exo_sim]=""
ALL="${T}SensorFrame ${T}GaitPhase ${T}IntentEstimate ${T}DesiredTrajectory ${T}JointCommand ${T}Policy ${T}CycleRecord ${T}IntentModel"
PUB[exo_monitor]="";   SUB[exo_monitor]="$ALL"
PUB[exo_record]="";    SUB[exo_record]="$ALL"
PUB[exo_replay]="${ALL/${T}JointCommand /}"; SUB[exo_replay]=""
SERVICES=(exo_sim exo_can_io exo_gait_phase exo_trajectory exo_impedance exo_learner exo_monitor exo_record exo_replay)
[[ -n $EXPIRED ]] && { PUB[$EXPIRED]=""; SUB[$EXPIRED]="$ALL"; }
[[ -n $FOREIGN ]] && { PUB[$FOREIGN]=""; SUB[$FOREIGN]="$ALL"; }

# A minimal CA for `openssl ca`: it can set a start date in the past (the expired identity).
make_ca() {  # dir subject
  local dir=$1 subject=$2
  mkdir -p "$dir/newcerts"; : > "$dir/index.txt"; echo 1000 > "$dir/serial"
  cat > "$dir/ca.cnf" <<EOF
[ca]
default_ca = exo_ca
[exo_ca]
dir = $dir
database = \$dir/index.txt
new_certs_dir = \$dir/newcerts
serial = \$dir/serial
certificate = \$dir/ca.pem
private_key = \$dir/ca.key
default_md = sha256
policy = exo_policy
unique_subject = no
copy_extensions = none
[exo_policy]
countryName = optional
organizationName = supplied
commonName = supplied
[identity]
basicConstraints = CA:false
keyUsage = digitalSignature, keyAgreement
EOF
  openssl ecparam -name prime256v1 -genkey -noout -out "$dir/ca.key" 2>/dev/null
  openssl req -x509 -new -key "$dir/ca.key" -sha256 -days "$DAYS" -subj "$subject" \
    -out "$dir/ca.pem" 2>/dev/null
}
# identity name ca_dir [startdate enddate]
make_identity() {
  local name=$1 ca=$2 start=${3:-} end=${4:-}
  openssl ecparam -name prime256v1 -genkey -noout -out "$OUT/$name.key" 2>/dev/null
  openssl req -new -key "$OUT/$name.key" -subj "/C=ES/O=exo/CN=$name" -out "$ca/$name.csr" 2>/dev/null
  local dates=(-days "$DAYS")
  [[ -n $start ]] && dates=(-startdate "$start" -enddate "$end")
  openssl ca -batch -config "$ca/ca.cnf" -extensions identity -in "$ca/$name.csr" \
    -out "$OUT/$name.pem" -notext "${dates[@]}" 2>"$ca/$name.log" ||
    { cat "$ca/$name.log" >&2; exit 1; }
}
sign() {  # in.xml out.p7s
  openssl smime -sign -in "$1" -text -out "$2" -signer "$OUT/ca.pem" -inkey "$OUT/ca.key" 2>/dev/null
}

CA_DIR=$OUT/.ca
rm -rf "$CA_DIR"; make_ca "$CA_DIR" "/C=ES/O=exo/CN=exo site CA"
cp "$CA_DIR/ca.key" "$CA_DIR/ca.pem" "$OUT/"
for s in "${SERVICES[@]}"; do make_identity "$s" "$CA_DIR"; done
if [[ -n $EXPIRED ]]; then
  make_identity "$EXPIRED" "$CA_DIR" "$(date -u -d '-30 days' +%y%m%d%H%M%SZ)" \
    "$(date -u -d '-1 day' +%y%m%d%H%M%SZ)"
fi
if [[ -n $FOREIGN ]]; then
  rm -rf "$OUT/.foreign_ca"; make_ca "$OUT/.foreign_ca" "/C=ES/O=elsewhere/CN=another CA"
  make_identity "$FOREIGN" "$OUT/.foreign_ca"
fi

domains() {
  if [[ -n $DOMAIN ]]; then echo "<domains><id>$DOMAIN</id></domains>"
  else echo "<domains><id_range><min>0</min><max>232</max></id_range></domains>"; fi
}
topic_rule() {  # expression metadata data
  cat <<EOF
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>false</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>$2</metadata_protection_kind>
          <data_protection_kind>$3</data_protection_kind>
        </topic_rule>
EOF
}
{
  echo '<?xml version="1.0" encoding="UTF-8"?>'
  echo '<!-- Generated by deploy/security/make_security.sh; docs/security.md. -->'
  echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="omg_shared_ca_governance.xsd">'
  echo '  <domain_access_rules>'
  echo '    <domain_rule>'
  echo "      $(domains)"
  echo '      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>'
  echo '      <enable_join_access_control>true</enable_join_access_control>'
  echo '      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>'
  echo '      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>'
  echo '      <rtps_protection_kind>NONE</rtps_protection_kind>'
  echo '      <topic_access_rules>'
  for t in Policy IntentModel CycleRecord; do topic_rule "${T}$t" ENCRYPT ENCRYPT; done
  topic_rule "*" "$RT_PROTECTION" NONE
  echo '      </topic_access_rules>'
  echo '    </domain_rule>'
  echo '  </domain_access_rules>'
  echo '</dds>'
} > governance.xml
sign governance.xml governance.p7s

not_before=$(date -u +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$DAYS days" +%Y-%m-%dT%H:%M:%S)
topics_xml() { for t in $1; do printf '<topic>%s</topic>' "$t"; done; }
for s in "${SERVICES[@]}" $EXPIRED $FOREIGN; do
  {
    echo '<?xml version="1.0" encoding="UTF-8"?>'
    echo '<!-- Generated by deploy/security/make_security.sh; docs/security.md. -->'
    echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="omg_shared_ca_permissions.xsd">'
    echo '  <permissions>'
    echo "    <grant name=\"$s\">"
    echo "      <subject_name>CN=$s, O=exo, C=ES</subject_name>"
    echo "      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>"
    echo '      <allow_rule>'
    echo "        $(domains)"
    echo "        <publish><topics>$(topics_xml "${PUB[$s]} ${T}ServiceStatus")</topics></publish>"
    echo "        <subscribe><topics>$(topics_xml "${SUB[$s]} ${T}ServiceStatus")</topics></subscribe>"
    echo '      </allow_rule>'
    echo '      <default>DENY</default>'
    echo '    </grant>'
    echo '  </permissions>'
    echo '</dds>'
  } > "permissions_$s.xml"
  sign "permissions_$s.xml" "permissions_$s.p7s"
  cat > "profile_$s.xml" <<EOF
<?xml version="1.0" encoding="UTF-8" ?>
<!-- Generated by deploy/security/make_security.sh: DDS Security for $s (docs/security.md).
     FASTRTPS_DEFAULT_PROFILES_FILE=$OUT/profile_$s.xml; the service's dds.transport still
     chooses the transports. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="exo_secure_$s" is_default_profile="true">
      <rtps>
        <propertiesPolicy>
          <properties>
            <property><name>dds.sec.auth.plugin</name><value>builtin.PKI-DH</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.identity_ca</name><value>file://$OUT/ca.pem</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name><value>file://$OUT/$s.pem</value></property>
            <property><name>dds.sec.auth.builtin.PKI-DH.private_key</name><value>file://$OUT/$s.key</value></property>
            <property><name>dds.sec.access.plugin</name><value>builtin.Access-Permissions</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name><value>file://$OUT/ca.pem</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.governance</name><value>file://$OUT/governance.p7s</value></property>
            <property><name>dds.sec.access.builtin.Access-Permissions.permissions</name><value>file://$OUT/permissions_$s.p7s</value></property>
            <property><name>dds.sec.crypto.plugin</name><value>builtin.AES-GCM-GMAC</value></property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>
  </profiles>
</dds>
EOF
done
chmod 600 ./*.key
echo "make_security: CA, ${#SERVICES[@]} identities${EXPIRED:+, expired $EXPIRED}${FOREIGN:+, foreign $FOREIGN}, governance and permissions (signed) in $OUT"
