// `basintwin cases`: the server's case catalogue with its derived columns.
#include <memory>

#include "client-cli/commands.hpp"
#include "client-cli/output.hpp"

namespace basintwin::cli {

namespace {

void show_case(Session& session, Client& client, const std::string& name) {
  v1::GetCaseRequest request;
  request.set_name(name);
  v1::GetCaseResponse response;
  const grpc::Status status = client.catalog().GetCase(client.context().get(), request, &response);
  if (status.error_code() == grpc::StatusCode::NOT_FOUND) {
    throw CliError(ExitCode::kNotFound, "case " + name + " is not in the server's catalogue (" +
                                            status.error_message() + ").");
  }
  client.check(status, "reading case " + name + " (basintwin.v1.CaseCatalog)");
  const nlohmann::json spec = parse_or_string(response.spec_json());
  if (session.options.output == OutputFormat::kJson) {
    nlohmann::json json = to_json(response.summary());
    json["spec"] = spec;
    // The fields the catalogue fixes (older servers: none given): the spec to edit.
    if (!response.explicit_spec_json().empty()) {
      json["explicit_spec"] = parse_or_string(response.explicit_spec_json());
    }
    print_json(session.io.out, json);
    return;
  }
  session.io.out << spec.dump(2) << "\n";
}

}  // namespace

void register_case_commands(CLI::App& app, Session& session) {
  auto* cmd = app.add_subcommand("cases", "List the server's case catalogue with derived columns");
  cmd->footer(
      "Columns: Hs [m], eta_peak (linear focus amplitude A) [m], Tp [s], phase psi [deg],\n"
      "sigma_theta spreading [deg], kp deep-water peak wave number (2 pi/Tp)^2/g [rad/m],\n"
      "kp_fd finite-depth kp, kp*eta, kp*h, Hs/Lp steepness (deep-water kp, as the paper).\n"
      "Examples:\n"
      "  basintwin cases\n"
      "  basintwin cases --output json | jq -r '.[] | select(.phase_deg == 0) | .name'\n"
      "  basintwin cases F14 --output json | jq .explicit_spec > my-f14.json   # a spec to edit\n"
      "(.spec is the full spec; .explicit_spec holds only the catalogue's own fields, so that\n"
      "the derived ones, such as the component count, follow an edited duration or Tp.)");
  auto name = std::make_shared<std::string>();
  cmd->add_option("NAME", *name, "One case: its row and its full spec (docs/cases.md)");
  cmd->callback([&session, name] {
    Client client = connect(session);
    if (!name->empty()) {
      show_case(session, client, *name);
      return;
    }
    const auto cases = client.list_cases();
    if (session.options.output == OutputFormat::kJson) {
      nlohmann::json rows = nlohmann::json::array();
      for (const auto& c : cases) rows.push_back(to_json(c));
      print_json(session.io.out, rows);
      return;
    }
    Table table({"CASE", "FAMILY", "TYPE", "HS[m]", "ETA[m]", "TP[s]", "PHASE", "SIGMA", "KP",
                 "KP_FD", "KP*ETA", "KP*H", "HS/LP"},
                {false, false, false, true, true, true, true, true, true, true, true, true, true});
    for (const auto& c : cases) {
      table.add_row({c.name(), c.family(), c.wave_type(), fixed(c.hs_m(), 3),
                     fixed(c.eta_peak_m(), 3), fixed(c.tp_s(), 3), fixed(c.phase_deg(), 0),
                     fixed(c.spreading_deg(), 0), fixed(c.kp_deep_rad_per_m(), 4),
                     fixed(c.kp_finite_rad_per_m(), 4), fixed(c.kp_eta_peak(), 4),
                     fixed(c.kp_h(), 3), fixed(100.0 * c.steepness(), 2) + "%"});
    }
    table.print(session.io.out);
  });
}

}  // namespace basintwin::cli
