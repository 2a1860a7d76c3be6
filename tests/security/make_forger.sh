#!/usr/bin/env bash
# make_forger.sh MACHINE_DIR OUT_DIR ID: the documents of an insider who holds a genuine identity
# (MACHINE_DIR/ID/cert.pem and key.pem, issued by the machine's identity CA) but not the
# permissions CA's key: it makes a permissions CA of its own and signs with it a governance (the
# machine's rules) and permissions letting ID publish and subscribe every topic. Its own
# participant accepts them; the machine's participants check them against the real permissions
# CA (tests/security/attack_test.cpp). bash + openssl, like deploy/security/dozer-security-setup.
set -euo pipefail
[[ $# -eq 3 ]] || { echo "usage: $0 MACHINE_DIR OUT_DIR ID" >&2; exit 2; }
machine=$1 out=$2 id=$3
umask 077
mkdir -p "$out/ca" "$out/$id"
cp "$machine/ca/identity_ca.pem" "$machine/ca/identity_crl.pem" "$out/ca/"
cp "$machine/$id/cert.pem" "$machine/$id/key.pem" "$out/$id/"
openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$out/ca/permissions_ca.key" 2>/dev/null
openssl req -x509 -new -key "$out/ca/permissions_ca.key" -sha256 -days 30 -subj "/O=dozer/CN=dozer permissions CA" \
  -addext "basicConstraints=critical,CA:TRUE" -addext "keyUsage=critical,keyCertSign,cRLSign,digitalSignature" \
  -out "$out/ca/permissions_ca.pem" 2>/dev/null
sign() {
  openssl smime -sign -in "$1" -text -out "$2" -signer "$out/ca/permissions_ca.pem" \
    -inkey "$out/ca/permissions_ca.key" -md sha256
}
sign "$machine/governance.xml" "$out/governance.p7s"
cat >"$out/$id/permissions.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds>
  <permissions>
    <grant name="$id">
      <subject_name>CN=$id,O=dozer</subject_name>
      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>232</max></id_range></domains>
        <publish><topics><topic>*</topic></topics></publish>
        <subscribe><topics><topic>*</topic></topics></subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
sign "$out/$id/permissions.xml" "$out/$id/permissions.p7s"
chmod -R a+rX "$out"
