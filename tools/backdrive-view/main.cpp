// backdrive-view: the patient's screen and the therapist's panel of a run,
// live from its LCM channels (or from a log played onto the bus).
//
//   backdrive-view [--lcm-url URL] [--channel-prefix P] [--patient FILE]
//                  [--screenshot FILE.png --after S] [--timeout S]
//                  [--command-token-file FILE [--command-url URL] [--issuer NAME]]
//
// Another process than the control loop: it only subscribes, so however slow
// it draws, the loop does not wait for it. The patient screen shows the clock
// task's targets to scale, the hand, the current target highlighted, the law's
// reference (the channel's back wall) and, after games 5, 10, 15 and 20, the
// four score bars of 000 section III; the therapist's panel the live strip
// charts, t_m and k over the games, the loop's timing, the faults and the
// safety state, and with --patient the progress across sessions.
//
// With the run's session token (--command-token-file) the panel's Pause,
// Resume and Stop buttons send lcmt_command on PREFIX+BD_COMMAND; backdrive-run
// takes them only with --accept-commands, and a stop is its safe mode.
//
// --screenshot renders into a PNG and exits: at the first BD_STATE whose run
// time reaches --after S (or when the input ends, as a file:// provider's
// does), so that `--lcm-url 'file://LOG?speed=0'` gives the same picture every
// time. Under Xvfb (xvfb-run) it needs no display.

#include "live_view_model.hpp"
#include "therapy_report.hpp"

#include "backdrive/faults.hpp"
#include "backdrive/runtime/patient_record.hpp"
#include "backdrive/telemetry/commands.hpp"

#include <CLI/CLI.hpp>
#include <lcm/lcm.h>

#include <GLFW/glfw3.h>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wcast-align"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wnull-dereference"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wuseless-cast"
#include <imgui.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace {

using backdrive::Vector2;
using backdrive::tools::LiveViewModel;

struct Input {
  LiveViewModel* model = nullptr;
  double stop_at_s = -1.0;  // screenshot: stop taking messages once the run's time reaches this
  bool reached = false;
};

void on_lcm(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
  auto* in = static_cast<Input*>(user);
  if (in->reached) return;
  in->model->on_message(channel, static_cast<const std::uint8_t*>(rbuf->data), rbuf->data_size);
  if (in->stop_at_s >= 0.0 && in->model->states() > 0 && in->model->time_s() >= in->stop_at_s) in->reached = true;
}

ImU32 colour(const std::string& hex, int alpha = 255) {  // "#rrggbb", as tools::score_colour gives
  unsigned r = 0, g = 0, b = 0;
  if (std::sscanf(hex.c_str(), "#%02x%02x%02x", &r, &g, &b) != 3) return IM_COL32(255, 255, 255, alpha);
  return IM_COL32(r, g, b, alpha);
}

/// The patient's screen: the workspace to scale, targets, hand, guidance, scores.
void draw_patient(const LiveViewModel& m, ImVec2 origin, ImVec2 size) {
  ImDrawList* d = ImGui::GetWindowDrawList();
  d->AddRectFilled(origin, ImVec2(origin.x + size.x, origin.y + size.y), IM_COL32(18, 22, 34, 255));
  Vector2 lo, hi;
  m.bounds(lo, hi);
  const double scale = std::min(size.x / (hi[0] - lo[0]), size.y / (hi[1] - lo[1]));  // px per m, same on both axes
  const Vector2 mid = 0.5 * (lo + hi);
  auto px = [&](const Vector2& w) {
    return ImVec2(origin.x + 0.5F * size.x + static_cast<float>((w[0] - mid[0]) * scale),
                  origin.y + 0.5F * size.y - static_cast<float>((w[1] - mid[1]) * scale));
  };
  const float r_target = std::max(6.0F, static_cast<float>(0.012 * scale));
  const auto& targets = m.targets();
  for (std::size_t i = 0; i < targets.size(); ++i) {
    const bool current = static_cast<int>(i) + 1 == m.current_target();
    const ImVec2 c = px(targets[i]);
    if (current) {
      d->AddCircleFilled(c, r_target * 1.4F, IM_COL32(255, 200, 40, 255), 32);
    } else {
      d->AddCircle(c, r_target, IM_COL32(120, 150, 220, 255), 32, 2.5F);
    }
    char name[24];
    std::snprintf(name, sizeof name, "P%zu", i + 1);
    d->AddText(ImVec2(c.x + r_target * 1.6F, c.y - r_target * 1.6F), IM_COL32(160, 170, 200, 255), name);
  }
  if (targets.empty() && m.current_target() > 0) {  // a task without a known layout: the target alone
    d->AddCircleFilled(px(m.current_target_position()), r_target * 1.4F, IM_COL32(255, 200, 40, 255), 32);
  }
  if (m.states() > 0) {
    // The guidance: the law's reference. For the channel (and the clock's
    // minimum-jerk reference) it is the back wall behind the hand on the move's axis.
    const Vector2 ref = m.reference();
    Vector2 axis = m.current_target_position() - ref;
    if (axis.norm() < 1e-6) axis = Vector2(1.0, 0.0);
    axis.normalize();
    const Vector2 across(-axis[1], axis[0]);
    const double half = 0.025;
    d->AddLine(px(ref - half * across), px(ref + half * across), IM_COL32(230, 90, 200, 255), 4.0F);
    d->AddCircleFilled(px(m.hand()), r_target * 0.9F, IM_COL32(60, 220, 120, 255), 32);
    d->AddCircle(px(m.hand()), r_target * 0.9F, IM_COL32(255, 255, 255, 255), 32, 1.5F);
  }
  // Scale bar: 5 cm.
  const ImVec2 a(origin.x + 20.0F, origin.y + size.y - 20.0F);
  const ImVec2 b(a.x + static_cast<float>(0.05 * scale), a.y);
  d->AddLine(a, b, IM_COL32(200, 200, 200, 255), 2.0F);
  d->AddText(ImVec2(a.x, a.y - 18.0F), IM_COL32(200, 200, 200, 255), "5 cm");
  if (m.safe_mode()) d->AddText(ImVec2(origin.x + 20.0F, origin.y + 16.0F), IM_COL32(255, 80, 80, 255), "SAFE MODE");
  // The four scores after games 5, 10, 15 and 20 (000 section III): bars of
  // height and colour by performance.
  if (const auto* g = m.scores_to_show()) {
    const float w = size.x * 0.5F, h = size.y * 0.45F;
    const ImVec2 p0(origin.x + 0.25F * size.x, origin.y + 0.3F * size.y);
    d->AddRectFilled(p0, ImVec2(p0.x + w, p0.y + h), IM_COL32(0, 0, 0, 220), 8.0F);
    char title[64];
    std::snprintf(title, sizeof title, "Game %d", g->game);
    d->AddText(ImVec2(p0.x + 12.0F, p0.y + 8.0F), IM_COL32(255, 255, 255, 255), title);
    const double scores[4] = {g->initiation, g->moving, g->aiming, g->reaching};
    const char* names[4] = {"initiation", "moving", "aiming", "reaching"};
    const float bw = w / 9.0F, base = p0.y + h - 28.0F, top = p0.y + 34.0F;
    for (int i = 0; i < 4; ++i) {
      const double s = std::clamp(scores[i], 0.0, 1.0);
      const float x0 = p0.x + bw * (1.0F + 2.0F * static_cast<float>(i));
      const float y1 = base - static_cast<float>(s) * (base - top);
      d->AddRectFilled(ImVec2(x0, y1), ImVec2(x0 + bw, base), colour(backdrive::tools::score_colour(s)));
      d->AddText(ImVec2(x0 - 4.0F, base + 6.0F), IM_COL32(220, 220, 220, 255), names[i]);
    }
  }
}

void plot(const char* label, const std::vector<float>& v, float lo, float hi, const char* overlay) {
  ImGui::PlotLines(label, v.data(), static_cast<int>(v.size()), 0, overlay, lo, hi, ImVec2(0, 70));
}

float top_of(const std::vector<float>& v, float at_least) {
  float t = at_least;
  for (float x : v) t = std::max(t, x);
  return 1.1F * t;
}

/// The therapist's panel.
/// The therapist's pause, resume and stop, sent on PREFIX+BD_COMMAND when
/// the view was given the run's session token (--command-token-file).
struct CommandButtons {
  std::unique_ptr<backdrive::telemetry::CommandSender> sender;  // null: commands off
  std::string status = "commands off (backdrive-view --command-token-file FILE)";
  // A stop is sent again every 200 ms until the run's state shows safe mode
  // (a datagram can be lost before the run's gate), for at most 5 s.
  int stop_repeats_left = 0;
  std::chrono::steady_clock::time_point last_stop{};
};

/// One row at a fixed place, the top of the panel (tests click it there, docs/view.md):
/// Pause at x 8-108, Resume at 116-216, Stop from 224 to the panel's right edge, y 26-62.
void draw_commands(CommandButtons& c, const LiveViewModel& m) {
  using backdrive::telemetry::Command;
  ImGui::SetCursorPos(ImVec2(8.0F, 26.0F));
  const bool on = c.sender != nullptr;
  if (!on) ImGui::BeginDisabled();
  Command pressed = Command::kNone;
  if (ImGui::Button("Pause", ImVec2(100.0F, 36.0F))) pressed = Command::kPause;
  ImGui::SameLine(116.0F);
  if (ImGui::Button("Resume", ImVec2(100.0F, 36.0F))) pressed = Command::kResume;
  ImGui::SameLine(224.0F);
  ImGui::PushStyleColor(ImGuiCol_Button, IM_COL32(0xb0, 0x20, 0x20, 255));
  ImGui::PushStyleColor(ImGuiCol_ButtonHovered, IM_COL32(0xd0, 0x30, 0x30, 255));
  ImGui::PushStyleColor(ImGuiCol_ButtonActive, IM_COL32(0xf0, 0x40, 0x40, 255));
  if (ImGui::Button("STOP: safe mode", ImVec2(-1.0F, 36.0F))) pressed = Command::kStop;
  ImGui::PopStyleColor(3);
  if (!on) ImGui::EndDisabled();
  const auto now = std::chrono::steady_clock::now();
  if (c.stop_repeats_left > 0 && m.safe_mode()) {
    c.stop_repeats_left = 0;
    c.status = "stop taken: the run is in safe mode";
  } else if (c.stop_repeats_left > 0 && on && now - c.last_stop >= std::chrono::milliseconds(200)) {
    --c.stop_repeats_left;
    c.last_stop = now;
    (void)c.sender->send(Command::kStop);
  }
  if (pressed == Command::kStop) {
    c.stop_repeats_left = 25;
    c.last_stop = now;
  }
  if (pressed != Command::kNone && on) {
    char line[160];
    if (c.sender->send(pressed)) {
      std::snprintf(line, sizeof line, "sent %s (sequence %lld) at run time %.1f s", backdrive::telemetry::to_string(pressed),
                    static_cast<long long>(c.sender->last_sequence()), m.time_s());
    } else {
      std::snprintf(line, sizeof line, "NOT SENT: %s (LCM refused to publish)", backdrive::telemetry::to_string(pressed));
    }
    c.status = line;
    std::printf("backdrive-view: %s\n", line);
    std::fflush(stdout);
  }
  ImGui::TextUnformatted(c.status.c_str());
  ImGui::Separator();
}

void draw_panel(const LiveViewModel& m, const std::optional<backdrive::runtime::PatientRecord>& record) {
  ImGui::Text("%s  controller %s  task %s", m.robot().c_str(), m.controller().c_str(), m.task().c_str());
  ImGui::Text("t = %.1f s   %s", m.time_s(), m.safe_mode() ? "SAFE MODE" : (m.phase() == 1 ? "ramping down" : "running"));
  char faults[256];
  backdrive::format_fault_names(m.fault_bits(), faults, sizeof faults);
  ImGui::Text("faults: %s", m.fault_bits() == 0U ? "none" : faults);
  ImGui::Text("wake-up latency max %.0f us, p99.9 %.0f us; overruns %lld, missed ticks %lld, dropped %lld",
              m.wakeup_latency_max_us(), m.wakeup_latency_p999_us(), static_cast<long long>(m.overruns()),
              static_cast<long long>(m.missed_ticks()), static_cast<long long>(m.telemetry_dropped()));
  ImGui::Separator();
  std::vector<float> f, k, s;
  for (const auto& p : m.strip()) {
    f.push_back(static_cast<float>(p.force_N));
    k.push_back(static_cast<float>(p.stiffness));
    s.push_back(static_cast<float>(p.support_N));
  }
  char o[64];
  std::snprintf(o, sizeof o, "|F| %.1f N", f.empty() ? 0.0F : f.back());
  plot("force", f, 0.0F, top_of(f, 5.0F), o);
  std::snprintf(o, sizeof o, "k %.0f N/m", k.empty() ? 0.0F : k.back());
  plot("stiffness", k, 0.0F, top_of(k, 10.0F), o);
  std::snprintf(o, sizeof o, "support %.1f N", s.empty() ? 0.0F : s.back());
  plot("support", s, 0.0F, top_of(s, 5.0F), o);
  std::vector<float> tm, kg;
  for (const auto& g : m.games()) {
    tm.push_back(static_cast<float>(g.t_m_after_s));
    kg.push_back(static_cast<float>(g.k_after_N_per_m));
  }
  std::snprintf(o, sizeof o, "t_m %.2f s (%zu games)", tm.empty() ? 0.0F : tm.back(), tm.size());
  plot("t_m", tm, 0.0F, top_of(tm, 1.0F), o);
  std::snprintf(o, sizeof o, "k %.0f N/m", kg.empty() ? 0.0F : kg.back());
  plot("k (games)", kg, 0.0F, top_of(kg, 10.0F), o);
  if (record) {
    std::vector<float> st, sk;
    for (const auto& session : record->sessions) {
      if (session.games.empty()) continue;
      st.push_back(static_cast<float>(session.games.back().t_m_after_s));
      sk.push_back(static_cast<float>(session.games.back().k_after_N_per_m));
    }
    ImGui::Text("patient %s: %zu sessions", record->patient_id.c_str(), record->sessions.size());
    plot("t_m (sessions)", st, 0.0F, top_of(st, 1.0F), "t_m at each session's end");
    plot("k (sessions)", sk, 0.0F, top_of(sk, 10.0F), "k at each session's end");
  }
  ImGui::Separator();
  for (const auto& e : m.events()) ImGui::TextUnformatted(e.c_str());
}

bool save_png(const std::string& file, int w, int h) {
  std::vector<unsigned char> px(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3U);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, w, h, GL_RGB, GL_UNSIGNED_BYTE, px.data());
  stbi_flip_vertically_on_write(1);
  return stbi_write_png(file.c_str(), w, h, 3, px.data(), w * 3) != 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"backdrive-view: the patient's screen and the therapist's panel of a backdrive run, from its LCM\n"
               "channels (live, or a log played with backdrive-replay play or lcm-logplayer)."};
  std::optional<std::string> url;
  std::string prefix;
  std::string patient;
  std::string screenshot;
  double after_s = 0.0;
  double timeout_s = 60.0;
  int width = 1280, height = 720;
  std::string token_file;
  std::optional<std::string> command_url;
  std::string issuer = "backdrive-view";
  double max_fps = 60.0;
  app.add_option("--lcm-url", url, "LCM provider URL (default: LCM's own; a log: 'file://LOG?speed=0')");
  app.add_option("--channel-prefix", prefix, "the run's --channel-prefix");
  app.add_option("--patient", patient, "the patient record (JSON) for the progress across sessions");
  app.add_option("--screenshot", screenshot, "render into this PNG and exit (see --after)");
  app.add_option("--after", after_s, "--screenshot: at the first state whose run time reaches S seconds")->check(CLI::NonNegativeNumber);
  app.add_option("--timeout", timeout_s, "--screenshot: give up after S seconds of wall time without it (exit 1)")
      ->check(CLI::PositiveNumber);
  app.add_option("--size", width, "window width in pixels (height: 9/16 of it)")->check(CLI::Range(640, 3840));
  app.add_option("--max-fps", max_fps, "live: at most this many frames a second (the display's vsync may hold it lower)")
      ->check(CLI::Range(1.0, 240.0));
  app.add_option("--command-token-file", token_file,
                 "the run's session token (backdrive-run --accept-commands printed it): enables the panel's Pause, "
                 "Resume and Stop, sent on PREFIX+BD_COMMAND (off without it)");
  app.add_option("--command-url", command_url, "--command-token-file: the LCM URL to send on (default: --lcm-url)");
  app.add_option("--issuer", issuer, "--command-token-file: the name the run logs with each command (1 to 32 characters)");
  CLI11_PARSE(app, argc, argv);
  height = width * 9 / 16;

  std::optional<backdrive::runtime::PatientRecord> record;
  if (!patient.empty()) {
    try {
      record = backdrive::runtime::load_patient_record(patient);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "backdrive-view: error: %s\n", e.what());
      return 2;
    }
  }
  CommandButtons buttons;
  if (!token_file.empty()) {
    try {
      backdrive::telemetry::CommandSenderOptions so;
      so.lcm_url = command_url ? command_url : url;
      so.channel_prefix = prefix;
      so.token = backdrive::telemetry::read_command_token_file(token_file);
      so.issuer = issuer;
      buttons.sender = std::make_unique<backdrive::telemetry::CommandSender>(so);
      buttons.status = "commands on " + buttons.sender->channel();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "backdrive-view: error: %s\n", e.what());
      return 2;
    }
  } else if (command_url) {
    std::fprintf(stderr, "backdrive-view: error: --command-url needs --command-token-file\n");
    return 2;
  }
  lcm_t* lcm = lcm_create(url ? url->c_str() : nullptr);
  if (lcm == nullptr) {
    std::fprintf(stderr, "backdrive-view: error: cannot create LCM on URL '%s'\n", url ? url->c_str() : "(LCM default)");
    return 2;
  }
  LiveViewModel model(prefix);
  Input input;
  input.model = &model;
  if (!screenshot.empty()) input.stop_at_s = after_s;
  lcm_subscribe(lcm, (prefix + "BD_.*").c_str(), &on_lcm, &input);

  if (glfwInit() == GLFW_FALSE) {
    std::fprintf(stderr, "backdrive-view: error: no display (GLFW could not start; headless: xvfb-run backdrive-view ...)\n");
    lcm_destroy(lcm);
    return 2;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 0);
  GLFWwindow* window = glfwCreateWindow(width, height, "backdrive-view", nullptr, nullptr);
  if (window == nullptr) {
    std::fprintf(stderr, "backdrive-view: error: cannot open an OpenGL 3.0 window\n");
    glfwTerminate();
    lcm_destroy(lcm);
    return 2;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(screenshot.empty() ? 1 : 0);  // the display's rate; a screenshot does not wait for it
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  ImGui::StyleColorsDark();
  ImGui_ImplGlfw_InitForOpenGL(window, true);
  ImGui_ImplOpenGL3_Init("#version 130");

  const auto t0 = std::chrono::steady_clock::now();
  bool input_ended = false;
  int frames_after = -1;  // screenshot: frames drawn since the input stopped
  const auto frame_period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / max_fps));
  auto next_frame = t0;
  int status = 0;
  while (glfwWindowShouldClose(window) == GLFW_FALSE) {
    glfwPollEvents();
    // Messages until the next frame is due: live, at most --max-fps frames a
    // second (without a display's vsync, Xvfb's for one, the loop would spin);
    // a screenshot takes messages for 200 ms a frame until its time.
    const auto frame_start = std::chrono::steady_clock::now();
    const auto budget = screenshot.empty() ? next_frame : frame_start + std::chrono::milliseconds(200);
    while (!input.reached && !input_ended) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(budget - std::chrono::steady_clock::now());
      if (left.count() <= 0) break;
      const int r = lcm_handle_timeout(lcm, static_cast<int>(std::min<long long>(left.count(), screenshot.empty() ? 1000 : 5)));
      if (r < 0) input_ended = true;  // a file:// provider at its end
      // (a provider without a file descriptor, memq://, returns at once: wait the millisecond here)
      if (r == 0) std::this_thread::sleep_until(std::min(budget, std::chrono::steady_clock::now() + std::chrono::milliseconds(1)));
    }
    if (input_ended && screenshot.empty()) std::this_thread::sleep_until(budget);
    next_frame = std::max(budget, frame_start) + frame_period;
    int fb_w = 0, fb_h = 0;
    glfwGetFramebufferSize(window, &fb_w, &fb_h);
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    const float split = 0.58F * static_cast<float>(fb_w);
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(split, static_cast<float>(fb_h)));
    ImGui::Begin("patient", nullptr, ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove);
    draw_patient(model, ImGui::GetCursorScreenPos(), ImGui::GetContentRegionAvail());
    ImGui::End();
    ImGui::SetNextWindowPos(ImVec2(split, 0));
    ImGui::SetNextWindowSize(ImVec2(static_cast<float>(fb_w) - split, static_cast<float>(fb_h)));
    ImGui::Begin("therapist", nullptr, ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse);
    draw_commands(buttons, model);
    draw_panel(model, record);
    ImGui::End();
    ImGui::Render();
    glViewport(0, 0, fb_w, fb_h);
    glClearColor(0.05F, 0.05F, 0.08F, 1.0F);
    glClear(GL_COLOR_BUFFER_BIT);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
    if (!screenshot.empty()) {
      if ((input.reached || input_ended) && frames_after < 0) frames_after = 0;
      if (frames_after >= 0 && ++frames_after >= 3) {  // ImGui lays a window out on its first frames
        if (model.states() == 0) {
          std::fprintf(stderr, "backdrive-view: error: no BD_STATE on %s%s: nothing to draw\n", prefix.c_str(), "BD_STATE");
          status = 1;
        } else if (!save_png(screenshot, fb_w, fb_h)) {
          std::fprintf(stderr, "backdrive-view: error: cannot write %s\n", screenshot.c_str());
          status = 1;
        } else {
          std::printf("backdrive-view: %s at t = %.3f s (%lld states)\n", screenshot.c_str(), model.time_s(),
                      static_cast<long long>(model.states()));
        }
        break;
      }
      if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > timeout_s) {
        std::fprintf(stderr, "backdrive-view: error: no state at t >= %g s within %g s\n", after_s, timeout_s);
        status = 1;
        break;
      }
    }
    glfwSwapBuffers(window);
  }
  ImGui_ImplOpenGL3_Shutdown();
  ImGui_ImplGlfw_Shutdown();
  ImGui::DestroyContext();
  glfwDestroyWindow(window);
  glfwTerminate();
  lcm_destroy(lcm);
  return status;
}
