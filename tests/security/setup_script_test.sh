#!/usr/bin/env bash
# setup_script_test.sh SCRIPT: deploy/security/dozer-security-setup into a temporary directory:
# every certificate verifies against the identity CA, every signed document against the
# permissions CA (S/MIME, as Fast DDS checks it) and says the identity's subject; private keys are
# readable by their owner only; a second run changes no file; bad arguments exit 2.
set -euo pipefail
script=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
"$script" "$tmp/out" >/dev/null
ids=(dozer-mapping dozer-control dozer-sim dozer-operator dozer-lidar dozer-spy dozer-viz)
openssl smime -verify -in "$tmp/out/governance.p7s" -CAfile "$tmp/out/ca/permissions_ca.pem" -text \
  -out "$tmp/gov.xml" 2>/dev/null || fail "governance.p7s does not verify"
grep -q '<allow_unauthenticated_participants>false' "$tmp/gov.xml" || fail "governance allows unauthenticated participants"
grep -q '<discovery_protection_kind>ENCRYPT' "$tmp/gov.xml" || fail "discovery not protected"
grep -q '<liveliness_protection_kind>ENCRYPT' "$tmp/gov.xml" || fail "liveliness not protected"
grep -q '<data_protection_kind>ENCRYPT' "$tmp/gov.xml" || fail "data not encrypted"
for id in "${ids[@]}"; do
  d="$tmp/out/$id"
  openssl verify -CAfile "$tmp/out/ca/identity_ca.pem" "$d/cert.pem" >/dev/null || fail "$id: certificate"
  openssl x509 -in "$d/cert.pem" -noout -subject | grep -q "CN = $id" || fail "$id: subject"
  openssl smime -verify -in "$d/permissions.p7s" -CAfile "$tmp/out/ca/permissions_ca.pem" -text \
    -out "$tmp/perm.xml" 2>/dev/null || fail "$id: permissions.p7s does not verify"
  grep -q "<subject_name>CN=$id,O=dozer</subject_name>" "$tmp/perm.xml" || fail "$id: permissions subject"
  [[ $(stat -c %a "$d/key.pem") == 600 ]] || fail "$id: key.pem mode $(stat -c %a "$d/key.pem")"
done
# Who may publish what (the issue's rules).
pubs() { sed -n '/<publish>/,/<\/publish>/p' "$tmp/out/$1/permissions.xml" | grep -o '<topic>[^<]*' | sed 's/<topic>//' | sort | tr '\n' ' '; }
[[ "$(pubs dozer-mapping)" == "rt/dozer/design/surface rt/dozer/health rt/dozer/map/cutfill rt/dozer/map/tiles rt/dozer/reference/nominal_path " ]] || fail "mapping publishes: $(pubs dozer-mapping)"
[[ "$(pubs dozer-control)" == "rt/dozer/control/status rt/dozer/health rt/dozer/state/vehicle " ]] || fail "control publishes: $(pubs dozer-control)"
[[ "$(pubs dozer-operator)" == "rt/dozer/health rt/dozer/operator/command " ]] || fail "operator publishes: $(pubs dozer-operator)"
[[ "$(pubs dozer-sim)" == "rt/dozer/health rt/dozer/lidar/points rt/dozer/operator/command " ]] || fail "sim publishes: $(pubs dozer-sim)"
[[ -z "$(pubs dozer-spy)" ]] || fail "spy publishes: $(pubs dozer-spy)"
[[ "$(pubs dozer-viz)" == "rt/diagnostics rt/dozer/health rt/dozer/viz/* rt/tf " ]] || fail "viz publishes: $(pubs dozer-viz)"
# A second identity of a role, and revocation: the CRL starts empty, then lists the revoked one.
"$script" "$tmp/out" hmi-2:dozer-operator >/dev/null
[[ "$(pubs hmi-2)" == "rt/dozer/health rt/dozer/operator/command " ]] || fail "hmi-2 publishes: $(pubs hmi-2)"
grep -q "<subject_name>CN=hmi-2,O=dozer</subject_name>" "$tmp/out/hmi-2/permissions.xml" || fail "hmi-2: subject"
crl_ok() { openssl verify -crl_check -CRLfile "$tmp/out/ca/identity_crl.pem" -CAfile "$tmp/out/ca/identity_ca.pem" "$1" >/dev/null 2>&1; }
crl_ok "$tmp/out/hmi-2/cert.pem" || fail "hmi-2 fails the CRL check before revocation"
"$script" --revoke hmi-2 "$tmp/out" >/dev/null
crl_ok "$tmp/out/hmi-2/cert.pem" && fail "hmi-2 passes the CRL check after revocation"
crl_ok "$tmp/out/dozer-operator/cert.pem" || fail "dozer-operator fails the CRL check after hmi-2's revocation"
# Idempotent.
sums() { find "$tmp/out" -type f -exec md5sum {} + | sort; }
before=$(sums)
"$script" "$tmp/out" >/dev/null
[[ "$before" == "$(sums)" ]] || fail "a second run changed files"
# Bad arguments.
set +e
"$script" >/dev/null 2>&1; [[ $? -eq 2 ]] || fail "no OUTDIR: exit not 2"
"$script" --domain 999 "$tmp/x" >/dev/null 2>&1; [[ $? -eq 2 ]] || fail "domain 999: exit not 2"
"$script" "$tmp/x" '../evil' >/dev/null 2>&1; [[ $? -eq 2 ]] || fail "identity ../evil: exit not 2"
"$script" --revoke dozer-spy "$tmp/none" >/dev/null 2>&1; [[ $? -eq 2 ]] || fail "--revoke without a CA: exit not 2"
[[ ! -e "$tmp/none/ca/identity_ca.key" ]] || fail "--revoke without a CA made one"
echo "dozer-security-setup: ${#ids[@]} identities verified, idempotent"
