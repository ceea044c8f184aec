#include <peridsif/base/exceptions.h>
#include <peridsif/parallel/communication.h>
#include <peridsif/solver/crack_recorder.h>
#include <peridsif/solver/pd_solver.h>

#include <filesystem>
#include <iomanip>

namespace peridsif::solver
{
  CrackRecorder::CrackRecorder(const PdSolver &solver, const growth::CrackGrowthParameters &growth,
                               std::string directory)
    : m_solver(solver)
    , m_growth(growth)
    , m_directory(std::move(directory))
  {}

  CrackRecorder::~CrackRecorder() = default;

  void CrackRecorder::start()
  {
    m_started       = true;
    m_positions     = m_solver.gather_owned(m_solver.positions(), 2);
    if (parallel::rank() != 0)
      return;
    std::filesystem::create_directories(m_directory);
    const auto &domain = m_solver.domain();
    {
      std::ofstream outline(m_directory + "/outline.csv");
      outline << std::setprecision(12) << "x0,y0,x1,y1,kind\n";
      for (const auto &ring : domain.rings)
        for (std::size_t k = 0; k < ring.size(); ++k)
          {
            const Point2 &a = ring[k], &b = ring[(k + 1) % ring.size()];
            outline << a.x << ',' << a.y << ',' << b.x << ',' << b.y << ",boundary\n";
          }
      for (const auto &s : domain.crack_segments())
        outline << s.a.x << ',' << s.a.y << ',' << s.b.x << ',' << s.b.y << ",crack\n";
      require(static_cast<bool>(outline), "cannot write " + m_directory + "/outline.csv");
    }
    m_damage.open(m_directory + "/damage_map.csv");
    m_path.open(m_directory + "/crack_path.csv");
    require(m_damage && m_path, "cannot write the crack outputs into " + m_directory);
    m_damage << std::setprecision(9) << "time,x,y,damage\n";
    m_path << std::setprecision(9) << "time,tip,x,y,speed,K_I,K_II,G,branch\n";

    std::vector<std::pair<Point2, Point2>> tips;
    for (const auto &crack : domain.cracks)
      for (std::size_t k = 0; k < crack.tips.size(); ++k)
        tips.emplace_back(crack.tips[k], crack.tip_directions[k]);
    growth::TrackingOptions options;
    options.spacing          = m_solver.spacing();
    options.horizon          = m_solver.horizon();
    options.damage_threshold = m_growth.damage_threshold;
    options.speed_window     = m_growth.speed_window;
    m_tracker                = std::make_unique<growth::TipTracker>(tips, options);
  }

  void CrackRecorder::record(const dynamics::State &state)
  {
    if (!m_started)
      start();
    const auto damage = m_solver.gather_owned(m_solver.new_damage(), 1);
    if (parallel::rank() != 0)
      return;
    std::vector<Point2> points;
    std::vector<double> values;
    for (std::size_t i = 0; i < damage.size(); ++i)
      if (damage[i] > 0.)
        {
          points.push_back({m_positions[2 * i], m_positions[2 * i + 1]});
          values.push_back(damage[i]);
          m_damage << state.time << ',' << points.back().x << ',' << points.back().y << ','
                   << damage[i] << '\n';
        }
    const auto &tips = m_tracker->update(state.time, points, values);
    for (const auto &tip : tips)
      {
        m_path << state.time << ',' << tip.id << ',' << tip.position.x << ',' << tip.position.y
               << ',' << tip.speed << ",nan,nan,nan," << tip.branch << '\n';
        m_peak_speed = std::max(m_peak_speed, tip.speed);
        if (m_initiation_time < 0. && tip.advance > 0.)
          m_initiation_time = state.time;
      }
    m_damage.flush();
    m_path.flush();
    require(m_damage && m_path, "cannot write the crack outputs into " + m_directory);
  }

  std::vector<growth::TrackedTip> CrackRecorder::tips() const
  {
    return m_tracker ? m_tracker->tips() : std::vector<growth::TrackedTip>();
  }
} // namespace peridsif::solver
