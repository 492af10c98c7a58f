#pragma once
// Internal: the MuJoCo Menagerie Robotiq 2F-85 MJCF (BSD-2, read at run time from the shared
// data folder, never copied into the repository), cut into the sections the cell's generated
// world splices in: assets and defaults at the top, the gripper tree inside the free-jointed
// hand, its contact excludes, tendon, equalities and actuator beside the cell's own.
#include <string>

namespace pilegrasp::sim {

struct MenagerieSections {
  std::string file;       ///< the XML read
  std::string mesh_dir;   ///< absolute, from its <compiler meshdir> (relative to the file)
  std::string assets;     ///< inner XML of <asset>
  std::string defaults;   ///< inner XML of the top <default>
  std::string worldbody;  ///< inner XML of <worldbody> (the gripper tree)
  std::string contact;    ///< inner XML of <contact> (may be empty)
  std::string tendon;
  std::string equality;
  std::string actuator;
};

/// Reads and cuts the file; throws InputError naming the file and what is missing.
MenagerieSections read_menagerie_2f85(const std::string& xml_path);

}  // namespace pilegrasp::sim
