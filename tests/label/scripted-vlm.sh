# Sourced by the end-to-end scripts that label against scripted-vlm-server:
# start_scripted_vlm SERVER KEY_ENV KEY CONFIG_DIR [server options] starts it
# on 127.0.0.1 in the current folder (port, server.json), stops it when the
# script exits, and writes vlm.toml for `lsre label --config vlm.toml`
# (48-pixel views, the project's prompt, the key read from KEY_ENV).
start_scripted_vlm() {
  vlm_server=$1 vlm_key_env=$2 vlm_key=$3 vlm_config_dir=$4
  shift 4
  "$vlm_server" --key "$vlm_key" --port-file port --report server.json "$@" &
  server_pid=$!
  trap 'kill $server_pid 2>/dev/null || true' EXIT
  for _ in $(seq 100); do [ -s port ] && [ -s server.json ] && break; sleep 0.05; done
  [ -s port ] || { echo "scripted-vlm-server did not start" >&2; exit 1; }
  cat > vlm.toml <<TOML
[vlm]
base_url = "http://127.0.0.1:$(cat port)/v1"
model = "scripted-vl-1"
api_key_env = "$vlm_key_env"
prompt = "$vlm_config_dir/prompts/semantic_risk.md"
image_size = 48
TOML
  export "$vlm_key_env=$vlm_key"
  export no_proxy=127.0.0.1  # a proxy set for the machine must not carry test traffic
}
