// Plugin shim: exports the `ur5` arm, the `ur5_dry_run` arm and the `ur5_cell` cell.
#include <boost/dll/alias.hpp>
#include <pilegrasp/ur5/ur5_arm.hpp>

PILEGRASP_PLUGIN_LIBRARY(
    pilegrasp::make_plugin_entry<pilegrasp::ur5::Ur5Arm>("ur5", "1.0.0",
                                                         "UR5 over Dashboard, RTDE v2 and an uploaded register-handshake script"),
    pilegrasp::make_plugin_entry<pilegrasp::ur5::DryRunArm>("ur5_dry_run", "1.0.0",
                                                            "prints the PORT<TAB>payload lines the ur5 driver would send; no network"),
    pilegrasp::make_plugin_entry<pilegrasp::ur5::FixedCell>("ur5_cell", "1.0.0", "real cell with fixed calibrated table-to-base transform and bin"))
