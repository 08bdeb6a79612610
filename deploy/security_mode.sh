# shellcheck shell=bash
# Sourced by the benchmark scripts (deploy/bench_latency.sh, deploy/bench_vehicles.sh): sets the
# environment through which the DDS services choose DDS-Security, for one run.
#
#   security_mode MODE KEYSTORE
#     secure    QUAD_DDS_KEYSTORE = the caller's $QUAD_DDS_KEYSTORE if it was set when this file
#               was sourced, else KEYSTORE, made with deploy/make_keystore.sh on first use (its
#               output in KEYSTORE.make.log); QUAD_DDS_INSECURE unset
#     insecure  QUAD_DDS_INSECURE=1; QUAD_DDS_KEYSTORE unset
#     default   the caller's environment as it was when this file was sourced (the services'
#               own default)
#     secure-sign, secure-none  as secure with a keystore KEYSTORE-sign / KEYSTORE-none made
#               with KEYSTORE_PROTECTION=SIGN / NONE (deploy/make_keystore.sh): RTPS messages
#               authenticated only, or not protected (authentication and access control at
#               discovery only)
#   Any other MODE is an error (return status 2, message on stderr).
#
# Every service (quad_plant, quad_controller, quad_monitor, quadctl) reads these two variables
# (docs/services.md); a flag given on the command line overrides them.
security_mode_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
security_mode_user_keystore="${QUAD_DDS_KEYSTORE:-}"
security_mode_user_insecure="${QUAD_DDS_INSECURE:-}"

security_mode() {
  local mode="$1" keystore="$2"
  case "$mode" in
    secure-sign | secure-none)
      unset QUAD_DDS_INSECURE
      local protection="SIGN"
      if [ "$mode" = secure-none ]; then protection="NONE"; fi
      keystore="$keystore-${mode#secure-}"
      KEYSTORE_PROTECTION="$protection" bash "$security_mode_root/deploy/make_keystore.sh" \
        "$keystore" >"$keystore.make.log" 2>&1 || {
        echo "security_mode $mode: deploy/make_keystore.sh $keystore failed:" >&2
        cat "$keystore.make.log" >&2
        return 2
      }
      export QUAD_DDS_KEYSTORE="$keystore"
      ;;
    secure)
      unset QUAD_DDS_INSECURE
      if [ -n "$security_mode_user_keystore" ]; then
        keystore="$security_mode_user_keystore"
      else
        # make_keystore.sh does nothing when the keystore is complete.
        bash "$security_mode_root/deploy/make_keystore.sh" "$keystore" >"$keystore.make.log" 2>&1 || {
          echo "security_mode secure: deploy/make_keystore.sh $keystore failed:" >&2
          cat "$keystore.make.log" >&2
          return 2
        }
      fi
      export QUAD_DDS_KEYSTORE="$keystore"
      ;;
    insecure)
      unset QUAD_DDS_KEYSTORE
      export QUAD_DDS_INSECURE=1
      ;;
    default)
      unset QUAD_DDS_KEYSTORE QUAD_DDS_INSECURE
      if [ -n "$security_mode_user_keystore" ]; then export QUAD_DDS_KEYSTORE="$security_mode_user_keystore"; fi
      if [ -n "$security_mode_user_insecure" ]; then export QUAD_DDS_INSECURE="$security_mode_user_insecure"; fi
      ;;
    *)
      echo "security mode '$mode': allowed secure, secure-sign, secure-none, insecure, default" >&2
      return 2
      ;;
  esac
}
