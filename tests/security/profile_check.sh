#!/usr/bin/env bash
# profile_check.sh DEPLOY_FASTDDS_DIR: machine-secure.xml is machine.xml plus the participant's
# security properties — the same transport, discovery and per-topic QoS, so the secure link
# behaves like the plain one but for the cryptography. Also: every security property names a
# document under ${DOZER_SECURITY_DIR} as a file:// URI (Fast DDS 2.9 rejects "file:/path").
set -euo pipefail
dir=$1
strip() {  # the file without its leading comment and without the propertiesPolicy block
  sed -e '1,/^-->$/d' -e '/<propertiesPolicy>/,/<\/propertiesPolicy>/d' "$1"
}
if ! diff <(strip "$dir/machine.xml") <(strip "$dir/machine-secure.xml"); then
  echo "machine-secure.xml differs from machine.xml outside its security properties (diff above)" >&2
  exit 1
fi
props=$(sed -n '/<propertiesPolicy>/,/<\/propertiesPolicy>/p' "$dir/machine-secure.xml")
for p in dds.sec.auth.plugin dds.sec.access.plugin dds.sec.crypto.plugin \
         dds.sec.auth.builtin.PKI-DH.identity_ca dds.sec.auth.builtin.PKI-DH.identity_certificate \
         dds.sec.auth.builtin.PKI-DH.private_key dds.sec.auth.builtin.PKI-DH.identity_crl dds.sec.access.builtin.Access-Permissions.permissions_ca \
         dds.sec.access.builtin.Access-Permissions.governance dds.sec.access.builtin.Access-Permissions.permissions; do
  grep -q "<name>$p</name>" <<<"$props" || { echo "machine-secure.xml lacks $p" >&2; exit 1; }
done
# shellcheck disable=SC2016  # the ${...} is literal: the profile's own placeholder
if grep -o '<value>file:[^<]*' <<<"$props" | grep -v '^<value>file://\${DOZER_SECURITY_DIR}/'; then
  echo "a document URI above is not file://\${DOZER_SECURITY_DIR}/..." >&2
  exit 1
fi
echo "machine-secure.xml = machine.xml + security properties"
