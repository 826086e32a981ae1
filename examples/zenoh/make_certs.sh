#!/bin/sh
# A throw-away CA plus server (CN localhost) and client (CN cosim-master) certificates
# for server_tls.json5 / client_tls.json5. Needs the openssl CLI. Not for production.
set -e
d=${1:-certs}; mkdir -p "$d"; cd "$d"
openssl req -x509 -newkey rsa:2048 -nodes -days 30 -subj "/CN=cosim-test-ca" -keyout ca-key.pem -out ca.pem
for who in server:localhost client:cosim-master; do
  name=${who%%:*}; cn=${who#*:}
  openssl req -newkey rsa:2048 -nodes -subj "/CN=$cn" -keyout "$name-key.pem" -out "$name.csr"
  printf "subjectAltName=DNS:%s\n" "$cn" > "$name.ext"
  openssl x509 -req -in "$name.csr" -CA ca.pem -CAkey ca-key.pem -CAcreateserial -days 30 \
    -extfile "$name.ext" -out "$name.pem"
  rm "$name.csr" "$name.ext"
done
