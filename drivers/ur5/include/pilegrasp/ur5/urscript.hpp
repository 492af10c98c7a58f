#pragma once
// URScript text: numbers formatted with a fixed locale and precision, the control script
// that runs the register handshake, and the handshake register layout it shares with the
// driver.
#include <pilegrasp/types.hpp>

#include <string>
#include <vector>

namespace pilegrasp::ur5 {

/// Command ids written to the command register (the ur_rtde numbering).
enum class Command : int { None = 0, MoveJ = 1, MoveL = 3, StopL = 33 };

/// Script state written by the control script to the state register.
enum class ScriptState : int { Busy = 0, ReadyForCommand = 1, DoneWithCommand = 2 };

/// RTDE register numbers of the handshake (the RTDE client range starts at 24).
struct RegisterLayout {
  int offset = 24;
  [[nodiscard]] int command_int() const { return offset; }       ///< input int: command id
  [[nodiscard]] int sequence_int() const { return offset + 1; }  ///< input int: request number
  [[nodiscard]] int state_int() const { return offset; }         ///< output int: ScriptState
  [[nodiscard]] int done_sequence_int() const { return offset + 1; }  ///< output int: last done
  [[nodiscard]] int argument_double(int k) const { return offset + k; }  ///< k = 0..7
};
inline constexpr int kArgumentCount = 8;  ///< 6 pose/joint values, speed, acceleration

/// "%.6f" in the C locale, whatever the process locale is. Throws InputError for NaN, Inf or
/// magnitudes above 1e6 (never valid in a motion command, and would bloat the text).
std::string format_number(double value);
/// "p[x,y,z,rx,ry,rz]" (position m, rotation vector rad).
std::string format_pose(const Pose& pose);
/// "[q0,...,q5]".
std::string format_joints(const std::vector<double>& q);

/// The URScript program uploaded on the script port: a loop executing movel / movej / stopl
/// requests through the register handshake (ready 1 -> command -> done 2 -> command 0 -> 1).
std::string control_script(const RegisterLayout& layout);
/// Name of the program's top-level function (what `def NAME():` declares).
inline constexpr const char* kControlScriptName = "pilegrasp_control";

}  // namespace pilegrasp::ur5
