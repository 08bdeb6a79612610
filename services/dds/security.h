#pragma once

// DDS-Security of the services: which identity each executable runs with, where its files are
// in a keystore made by deploy/make_keystore.sh, a check of those files that names the file and
// what is wrong before Fast DDS sees them, and the participant properties of Fast DDS's builtin
// plugins (authentication builtin.PKI-DH, access control builtin.Access-Permissions,
// cryptography builtin.AES-GCM-GMAC). docs/security.md has the governance, the permissions of
// each role and the partitions per vehicle.

#include <fastdds/rtps/attributes/PropertyPolicy.h>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace quad::services {

/// The identity a participant authenticates as; each has its own certificate and permissions.
enum class DdsRole {
  kPlant,       ///< publishes vehicle_state, plant_report; subscribes control_command
  kController,  ///< publishes control_command, controller_status; subscribes vehicle_state,
                ///< swap_request
  kMonitor,     ///< subscribes vehicle_state, control_command, controller_status, plant_report
  kOperator,    ///< quadctl: publishes swap_request; subscribes controller_status, plant_report
};

/// "plant", "controller", "monitor", "operator": the role's directory in a keystore.
const char* roleName(DdsRole role);
/// The role of a name of roleName(); nullopt for any other text.
std::optional<DdsRole> roleOfName(const std::string& name);

/// A keystore file that is missing, unreadable, malformed, outside its validity, not signed by
/// the keystore's CA, or not matching its certificate. what() names the file and the fault.
class KeystoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The files one participant needs, as deploy/make_keystore.sh lays them out under its DIR.
struct SecurityFiles {
  std::string ca;              ///< DIR/ca.pem: the identity CA
  /// DIR/permissions_ca.pem if that file exists (a keystore whose governance and permissions are
  /// signed by a CA of their own), else DIR/ca.pem, as deploy/make_keystore.sh makes it.
  std::string permissions_ca;
  std::string governance;   ///< DIR/governance.p7s
  std::string certificate;  ///< DIR/<role>/cert.pem
  std::string private_key;  ///< DIR/<role>/key.pem
  std::string permissions;  ///< DIR/<role>/permissions.p7s
};

/// Environment variables of resolveKeystore (also read by the services through it).
inline constexpr const char* kKeystoreEnvVar = "QUAD_DDS_KEYSTORE";
inline constexpr const char* kInsecureEnvVar = "QUAD_DDS_INSECURE";

/// The keystore directory of a participant, or "" for an explicit run without DDS-Security:
/// `insecure_flag`, else `keystore_flag`, else $QUAD_DDS_INSECURE=1, else $QUAD_DDS_KEYSTORE.
/// Throws std::invalid_argument for both flags, neither a keystore nor an opt-out, a
/// $QUAD_DDS_INSECURE other than 0 or 1, or a keystore that is not a directory.
std::string resolveKeystore(const std::string& keystore_flag, bool insecure_flag);

/// The files of `role` in the keystore directory `dir`, as absolute paths (not checked, except
/// whether DIR/permissions_ca.pem exists).
SecurityFiles keystoreFiles(const std::string& dir, DdsRole role);

/// Checks, with OpenSSL, what Fast DDS would otherwise refuse with a generic message: every file
/// exists and parses (PEM certificate, PEM private key, S/MIME document); the CA and the identity
/// certificate are within their validity at `now_unix_s` (default: now); the identity
/// certificate is issued and signed by the CA; the private key is the certificate's; the
/// governance and the permissions are signed by the CA; the permissions grant the certificate's
/// subject. Throws KeystoreError naming the file.
void checkKeystore(const SecurityFiles& files, std::optional<int64_t> now_unix_s = std::nullopt);

/// Adds the properties that enable the three builtin plugins with `files` to `properties`.
void addSecurityProperties(const SecurityFiles& files,
                           eprosima::fastrtps::rtps::PropertyPolicy* properties);

/// The DDS partition of one vehicle's topics: "quad_vehicle_<id>". Each plant and controller
/// publishes and subscribes in its vehicle's partition only, so it never receives another
/// vehicle's samples; the permissions of deploy/make_keystore.sh name the partitions a role may
/// use.
std::string vehiclePartition(uint32_t vehicle_id);
/// The partition expression of every vehicle ("quad_vehicle_*"), for a monitor of all vehicles.
inline constexpr const char* kEveryVehiclePartition = "quad_vehicle_*";

}  // namespace quad::services
