#include <pilegrasp/status.hpp>
#include <pilegrasp/ur5/urscript.hpp>

#include <charconv>
#include <cmath>
#include <sstream>

namespace pilegrasp::ur5 {

std::string format_number(double value) {
  if (!std::isfinite(value)) throw InputError("URScript number is not finite");
  if (std::abs(value) > 1e6) throw InputError("URScript number magnitude above 1e6");
  // std::to_chars is locale-independent by specification (no decimal comma, no grouping).
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), value, std::chars_format::fixed, 6);
  if (res.ec != std::errc()) throw InputError("URScript number could not be formatted");
  return std::string(buf, res.ptr);
}

std::string format_pose(const Pose& pose) {
  std::string s = "p[";
  for (int k = 0; k < 3; ++k) s += format_number(pose.position[k]) + ",";
  for (int k = 0; k < 3; ++k) s += format_number(pose.rotation[k]) + (k < 2 ? "," : "]");
  return s;
}

std::string format_joints(const std::vector<double>& q) {
  std::string s = "[";
  for (std::size_t i = 0; i < q.size(); ++i) s += format_number(q[i]) + (i + 1 < q.size() ? "," : "");
  return s + "]";
}

std::string control_script(const RegisterLayout& r) {
  std::ostringstream o;
  o.imbue(std::locale::classic());
  const auto arg = [&](int k) { return "read_input_float_register(" + std::to_string(r.argument_double(k)) + ")"; };
  std::string six;
  for (int k = 0; k < 6; ++k) six += arg(k) + (k < 5 ? ", " : "");
  o << "def " << kControlScriptName << "():\n"
    << "  write_output_integer_register(" << r.state_int() << ", 0)\n"
    << "  write_output_integer_register(" << r.done_sequence_int() << ", 0)\n"
    << "  while True:\n"
    << "    cmd = read_input_integer_register(" << r.command_int() << ")\n"
    << "    if cmd == 0:\n"
    << "      write_output_integer_register(" << r.state_int() << ", 1)\n"
    << "    else:\n"
    << "      seq = read_input_integer_register(" << r.sequence_int() << ")\n"
    << "      write_output_integer_register(" << r.state_int() << ", 0)\n"
    << "      if cmd == " << static_cast<int>(Command::MoveL) << ":\n"
    << "        movel(p[" << six << "], a=" << arg(7) << ", v=" << arg(6) << ")\n"
    << "      elif cmd == " << static_cast<int>(Command::MoveJ) << ":\n"
    << "        movej([" << six << "], a=" << arg(7) << ", v=" << arg(6) << ")\n"
    << "      elif cmd == " << static_cast<int>(Command::StopL) << ":\n"
    << "        stopl(" << arg(7) << ")\n"
    << "      end\n"
    << "      write_output_integer_register(" << r.done_sequence_int() << ", seq)\n"
    << "      write_output_integer_register(" << r.state_int() << ", 2)\n"
    << "      while read_input_integer_register(" << r.command_int() << ") != 0:\n"
    << "        sync()\n"
    << "      end\n"
    << "    end\n"
    << "    sync()\n"
    << "  end\n"
    << "end\n";
  return o.str();
}

}  // namespace pilegrasp::ur5
