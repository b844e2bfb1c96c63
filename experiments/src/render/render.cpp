// Off-screen VTK rendering of the skin: PNG frames and a contact sheet. Where there is
// no DISPLAY an Xvfb server is started for the duration of the rendering (-displayfd picks a
// free display number) and stopped afterwards.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vtkActor.h>
#include <vtkAutoInit.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkImageData.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "mssfem/experiments/drivers/simulate.hpp"
#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"

VTK_MODULE_INIT(vtkRenderingOpenGL2);
VTK_MODULE_INIT(vtkInteractionStyle);
VTK_MODULE_INIT(vtkRenderingFreeType);

extern char** environ;

namespace mssfem::experiments {
namespace {

/// The full path of an executable found on PATH, or empty.
std::string find_on_path(const std::string& exe) {
  const char* p = std::getenv("PATH");
  std::stringstream ss(p ? p : "/usr/bin:/bin");
  std::string dir;
  while (std::getline(ss, dir, ':'))
    if (!dir.empty() && ::access((dir + "/" + exe).c_str(), X_OK) == 0) return dir + "/" + exe;
  return "";
}
bool on_path(const std::string& exe) {
  return !find_on_path(exe).empty();
}

/// An Xvfb server for this process when DISPLAY is unset; restores the environment after.
class VirtualDisplay {
 public:
  VirtualDisplay() {
    const char* d = std::getenv("DISPLAY");
    if (d && *d) return;
    // The server is this process's helper: it gets SIGTERM when this process dies, however it
    // dies (PR_SET_PDEATHSIG), and inherits no descriptor but /dev/null and the pipe on which it
    // reports its display (an inherited descriptor would keep, e.g., MPI's orted waiting on its
    // parent's pipe after the parent is killed).
    const std::string exe = find_on_path("Xvfb");
    if (exe.empty()) throw std::runtime_error("render: Xvfb is not on PATH");
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("render: pipe() failed");
    std::vector<std::string> args = {
        exe, "-displayfd", "3", "-screen", "0", "1920x1080x24", "-nolisten", "tcp", "-noreset"};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ == 0) {  // async-signal-safe calls only until execve
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);
      if (::getppid() != parent) ::_exit(127);  // the parent died before the line above
      const int null = ::open("/dev/null", O_RDWR);
      if (null < 0 || ::dup2(null, 0) < 0 || ::dup2(null, 1) < 0 || ::dup2(null, 2) < 0 ||
          ::dup2(fds[1], 3) < 0 || ::fcntl(3, F_SETFD, 0) < 0)  // (dup2 onto itself keeps CLOEXEC)
        ::_exit(127);
      ::close_range(4, ~0U, 0);
      ::execve(exe.c_str(), argv.data(), environ);
      ::_exit(127);
    }
    const int spawn_errno = errno;
    ::close(fds[1]);
    if (pid_ < 0) {
      ::close(fds[0]);
      pid_ = -1;
      throw std::runtime_error(std::string("render: cannot start Xvfb: ") +
                               std::strerror(spawn_errno));
    }
    std::string num;
    char c;
    while (::read(fds[0], &c, 1) == 1 && c != '\n') num += c;
    ::close(fds[0]);
    if (num.empty()) {
      stop();
      throw std::runtime_error("render: Xvfb did not report a display number");
    }
    ::setenv("DISPLAY", (":" + num).c_str(), 1);
    started_ = true;
  }
  ~VirtualDisplay() { stop(); }
  VirtualDisplay(const VirtualDisplay&) = delete;
  VirtualDisplay& operator=(const VirtualDisplay&) = delete;

 private:
  void stop() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int st = 0;
      ::waitpid(pid_, &st, 0);
      pid_ = -1;
    }
    if (started_) ::unsetenv("DISPLAY");
    started_ = false;
  }
  pid_t pid_ = -1;
  bool started_ = false;
};

vtkNew<vtkPolyData> make_poly(const mesh::TriangleSurface& s, const Eigen::MatrixX3d& x,
                              const Eigen::VectorXd& scalar) {
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(x.rows());
  for (Eigen::Index i = 0; i < x.rows(); ++i) pts->SetPoint(i, x(i, 0), x(i, 1), x(i, 2));
  vtkNew<vtkCellArray> tris;
  for (Eigen::Index t = 0; t < s.triangles.rows(); ++t) {
    const vtkIdType ids[3] = {s.triangles(t, 0), s.triangles(t, 1), s.triangles(t, 2)};
    tris->InsertNextCell(3, ids);
  }
  vtkNew<vtkDoubleArray> a;
  a->SetName("u");
  a->SetNumberOfTuples(scalar.size());
  for (Eigen::Index i = 0; i < scalar.size(); ++i) a->SetValue(i, scalar(i));
  vtkNew<vtkPolyData> p;
  p->SetPoints(pts);
  p->SetPolys(tris);
  p->GetPointData()->SetScalars(a);
  return p;
}

vtkNew<vtkPolyData> make_points(const Eigen::MatrixX3d& x) {
  vtkNew<vtkPoints> pts;
  vtkNew<vtkCellArray> verts;
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const vtkIdType id = pts->InsertNextPoint(x(i, 0), x(i, 1), x(i, 2));
    verts->InsertNextCell(1, &id);
  }
  vtkNew<vtkPolyData> p;
  p->SetPoints(pts);
  p->SetVerts(verts);
  return p;
}

/// RGB pixels of the window (row 0 at the bottom, VTK convention).
struct Image {
  int w = 0, h = 0;
  std::vector<unsigned char> rgb;
};

void write_png(const std::string& path, const Image& im) {
  vtkNew<vtkImageData> data;
  data->SetDimensions(im.w, im.h, 1);
  data->AllocateScalars(VTK_UNSIGNED_CHAR, 3);
  std::memcpy(data->GetScalarPointer(), im.rgb.data(), im.rgb.size());
  mssfem::write_atomically_to_path(path, [&](const std::string& tmp) {
    vtkNew<vtkPNGWriter> w;
    w->SetFileName(tmp.c_str());
    w->SetInputData(data);
    w->Write();
    if (w->GetErrorCode() != vtkErrorCode::NoError || !std::filesystem::exists(tmp) ||
        std::filesystem::file_size(tmp) == 0)
      throw std::runtime_error("VTK failed to write '" + path +
                               "': " + vtkErrorCode::GetStringFromErrorCode(w->GetErrorCode()));
  });
}

/// Bounds over every frame, so that the camera stays fixed for the whole motion.
std::pair<Eigen::Vector3d, Eigen::Vector3d> bounds(const RenderScene& scene) {
  Eigen::Vector3d lo = scene.positions[0].colwise().minCoeff().transpose();
  Eigen::Vector3d hi = scene.positions[0].colwise().maxCoeff().transpose();
  for (const auto& p : scene.positions) {
    lo = lo.cwiseMin(p.colwise().minCoeff().transpose());
    hi = hi.cwiseMax(p.colwise().maxCoeff().transpose());
  }
  return {lo, hi};
}

/// The VTK pipeline of the frames: the skin coloured by |u| (a lookup table and a scalar bar),
/// the fixed and dragged nodes as points, a time label, and a camera fitted to every frame.
class FramePipeline {
 public:
  explicit FramePipeline(const RenderScene& scene) : scene_(scene) {
    win_->SetOffScreenRendering(1);
    win_->SetSize(scene.width, scene.height);
    win_->SetMultiSamples(0);
    ren_->SetBackground(1.0, 1.0, 1.0);
    win_->AddRenderer(ren_);
    add_skin();
    add_markers();
    add_labels();
    fit_camera();
  }

  /// Renders frame f into an image.
  Image render(size_t f) {
    auto poly = make_poly(*scene_.surface, scene_.positions[f], scene_.scalar[f]);
    normals_->SetInputData(poly);
    for (int k = 0; k < 2; ++k) {
      if (f < scene_.marker_points[k].size()) {
        auto pts = make_points(scene_.marker_points[k][f]);
        mk_mapper_[k]->SetInputData(pts);
        mk_actor_[k]->SetVisibility(1);
      } else {
        mk_actor_[k]->SetVisibility(0);
      }
    }
    std::ostringstream label;
    label.precision(3);
    label << scene_.title << "  t = " << std::fixed << scene_.times[f] << " s";
    text_->SetInput(label.str().c_str());
    win_->Render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(win_);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->Update();
    vtkImageData* img = grab->GetOutput();
    int dims[3];
    img->GetDimensions(dims);
    Image im;
    im.w = dims[0];
    im.h = dims[1];
    im.rgb.resize(static_cast<size_t>(im.w) * static_cast<size_t>(im.h) * 3);
    std::memcpy(im.rgb.data(), img->GetScalarPointer(), im.rgb.size());
    return im;
  }

 private:
  void add_skin() {
    lut_->SetHueRange(0.667, 0.0);
    lut_->SetTableRange(0.0, scene_.scalar_max);
    lut_->Build();
    normals_->SetFeatureAngle(60.0);
    normals_->SplittingOff();
    normals_->ConsistencyOn();
    mapper_->SetInputConnection(normals_->GetOutputPort());
    mapper_->SetLookupTable(lut_);
    mapper_->SetScalarRange(0.0, scene_.scalar_max);
    mapper_->ScalarVisibilityOn();
    actor_->SetMapper(mapper_);
    actor_->GetProperty()->SetInterpolationToPhong();
    actor_->GetProperty()->SetSpecular(0.2);
    ren_->AddActor(actor_);
  }
  void add_markers() {
    const double color[2][3] = {{0.1, 0.1, 0.1}, {0.85, 0.0, 0.6}};  // fixed, dragged
    for (int k = 0; k < 2; ++k) {
      mk_actor_[k]->SetMapper(mk_mapper_[k]);
      mk_actor_[k]->GetProperty()->SetColor(color[k][0], color[k][1], color[k][2]);
      mk_actor_[k]->GetProperty()->SetPointSize(3.0f);
      mk_actor_[k]->GetProperty()->SetRepresentationToPoints();
      mk_actor_[k]->GetProperty()->LightingOff();
      ren_->AddActor(mk_actor_[k]);
    }
  }
  void add_labels() {
    bar_->SetLookupTable(lut_);
    bar_->SetTitle(scene_.scalar_name.c_str());
    bar_->SetNumberOfLabels(3);
    bar_->SetWidth(0.08);
    bar_->SetHeight(0.5);
    bar_->SetPosition(0.9, 0.25);
    bar_->GetTitleTextProperty()->SetColor(0, 0, 0);
    bar_->GetLabelTextProperty()->SetColor(0, 0, 0);
    bar_->GetTitleTextProperty()->SetFontSize(12);
    bar_->GetLabelTextProperty()->SetFontSize(11);
    bar_->UnconstrainedFontSizeOn();
    ren_->AddViewProp(bar_);
    text_->GetTextProperty()->SetColor(0, 0, 0);
    text_->GetTextProperty()->SetFontSize(std::max(12, scene_.height / 20));
    text_->SetDisplayPosition(10, 10);
    ren_->AddViewProp(text_);
  }
  // Looking at the centre along -camera_direction, the bounds of every frame fitted.
  void fit_camera() {
    const auto [lo, hi] = bounds(scene_);
    const Eigen::Vector3d c = 0.5 * (lo + hi);
    const Eigen::Vector3d dir = scene_.camera_direction.normalized();
    vtkCamera* cam = ren_->GetActiveCamera();
    cam->SetFocalPoint(c.x(), c.y(), c.z());
    const double R = 0.5 * (hi - lo).norm();
    cam->SetPosition(c.x() + 4 * R * dir.x(), c.y() + 4 * R * dir.y(), c.z() + 4 * R * dir.z());
    cam->SetViewUp(scene_.view_up.x(), scene_.view_up.y(), scene_.view_up.z());
    const double b[6] = {lo.x(), hi.x(), lo.y(), hi.y(), lo.z(), hi.z()};
    ren_->ResetCamera(b);
    cam->Zoom(1.15);
    ren_->ResetCameraClippingRange(b);
  }

  const RenderScene& scene_;
  vtkNew<vtkRenderWindow> win_;
  vtkNew<vtkRenderer> ren_;
  vtkNew<vtkLookupTable> lut_;
  vtkNew<vtkPolyDataNormals> normals_;
  vtkNew<vtkPolyDataMapper> mapper_;
  vtkNew<vtkActor> actor_;
  vtkNew<vtkPolyDataMapper> mk_mapper_[2];
  vtkNew<vtkActor> mk_actor_[2];
  vtkNew<vtkScalarBarActor> bar_;
  vtkNew<vtkTextActor> text_;
};

/// Pixel (x, y), channel ch of an image.
unsigned char& pixel(Image& im, int x, int y, int ch) {
  return im.rgb[(static_cast<size_t>(y) * static_cast<size_t>(im.w) + static_cast<size_t>(x)) * 3 +
                static_cast<size_t>(ch)];
}

/// Contact sheet: tiles at half size (2x2 box filter), `columns` per row, first frame top left,
/// a thin grey frame between tiles.
Image contact_sheet(std::vector<Image>& images, const std::vector<int>& sheet, int columns) {
  const int tw = images[0].w / 2, th = images[0].h / 2;
  const int n = static_cast<int>(sheet.size());
  const int cols = std::min(columns, n), rows = (n + cols - 1) / cols;
  Image S;
  S.w = cols * tw;
  S.h = rows * th;
  S.rgb.assign(static_cast<size_t>(S.w) * static_cast<size_t>(S.h) * 3, 255);
  for (int k = 0; k < n; ++k) {
    Image& im = images.at(static_cast<size_t>(sheet[static_cast<size_t>(k)]));
    const int r = k / cols, col = k % cols;
    const int y0 = (rows - 1 - r) * th, x0 = col * tw;  // row 0 at the bottom in VTK images
    for (int y = 0; y < th; ++y)
      for (int x = 0; x < tw; ++x)
        for (int ch = 0; ch < 3; ++ch) {
          int sum = 0;
          for (int dy = 0; dy < 2; ++dy)
            for (int dx = 0; dx < 2; ++dx) sum += pixel(im, 2 * x + dx, 2 * y + dy, ch);
          pixel(S, x0 + x, y0 + y, ch) = static_cast<unsigned char>((sum + 2) / 4);
        }
    for (int x = 0; x < tw; ++x)
      for (int ch = 0; ch < 3; ++ch) pixel(S, x0 + x, y0, ch) = 200;
    for (int y = 0; y < th; ++y)
      for (int ch = 0; ch < 3; ++ch) pixel(S, x0, y0 + y, ch) = 200;
  }
  return S;
}

}  // namespace

bool rendering_available(std::string* why) {
  const char* d = std::getenv("DISPLAY");
  if (d && *d) return true;
  if (on_path("Xvfb")) return true;
  if (why) *why = "no DISPLAY and no Xvfb on the PATH";
  return false;
}

void render_frames(const RenderScene& scene, const std::vector<std::string>& png_paths,
                   const std::string& sheet_path, const std::vector<int>& sheet, int columns) {
  const size_t nf = scene.positions.size();
  if (!scene.surface || png_paths.size() != nf || scene.scalar.size() != nf ||
      scene.times.size() != nf)
    throw std::invalid_argument("render_frames: frames, scalars, times and paths differ in number");
  if (nf == 0) return;
  VirtualDisplay display;
  FramePipeline pipeline(scene);
  std::vector<Image> images(nf);
  for (size_t f = 0; f < nf; ++f) {
    images[f] = pipeline.render(f);
    write_png(png_paths[f], images[f]);
  }
  if (sheet.empty() || sheet_path.empty()) return;
  write_png(sheet_path, contact_sheet(images, sheet, columns));
}

}  // namespace mssfem::experiments
