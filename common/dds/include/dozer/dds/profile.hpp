#pragma once
// Fast DDS XML profile loading: which file, parameter expansion, and clear errors.
//
// Every participant dozer starts is created from a named participant profile in an XML file
// (DESIGN §5): by default deploy/fastdds/loopback.xml, which confines all traffic to 127.0.0.1.
// Never create a participant from a default-constructed DomainParticipantQos: Fast DDS 2.9 then
// ignores the XML and announces itself by multicast on every interface.

#include <filesystem>
#include <stdexcept>
#include <string>

namespace dozer::dds {

// A bad profile file, an unset ${VAR} in it, or an unknown profile name. what() is one line
// naming the file and the profile; services report it and exit with code 2.
class ProfileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Environment variable that selects the profile file when no explicit one is given.
inline constexpr const char* kProfileEnv = "DOZER_FASTDDS_PROFILE";
// Participant profile every dozer XML file defines.
inline constexpr const char* kDefaultParticipantProfile = "dozer_participant";

// The profile file to use: `configured` when not empty, else $DOZER_FASTDDS_PROFILE, else the
// installed or in-tree deploy/fastdds/loopback.xml (searched relative to the working directory,
// the executable's build tree and the install prefix). Throws ProfileError when none exists.
std::filesystem::path resolve_profile_file(const std::string& configured);

// Reads `file`, replaces every ${NAME} with the environment variable NAME (an unset one is a
// ProfileError naming it and the line) and loads the result into the participant factory.
// Loading the same file twice is a no-op. Throws ProfileError on any failure.
void load_profiles(const std::filesystem::path& file);

// ${NAME} expansion used by load_profiles, exposed for tests. `lookup` returns nullptr for unset.
std::string expand_variables(const std::string& text, const std::string& source_name,
                             const char* (*lookup)(const char*));

}  // namespace dozer::dds
