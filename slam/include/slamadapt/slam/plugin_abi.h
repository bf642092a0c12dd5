/* The C ABI between slamadapt and an external SLAM system built as a shared library.
 *
 * A plugin is a shared library exporting one function, SLAMADAPT_PLUGIN_ENTRY_SYMBOL:
 *
 *     const slamadapt_plugin_api* slamadapt_plugin_entry(uint32_t host_abi_version);
 *
 * It returns a pointer to a static table of function pointers (or NULL when it cannot serve that
 * host version). slamadapt loads the library with dlopen, checks `abi_version` (must equal the
 * host's SLAMADAPT_PLUGIN_ABI_VERSION) and `struct_size` (at least the size of the version-1
 * table), and wraps the instance in a slamadapt::slam::Pipeline (PluginPipeline, plugin.hpp).
 *
 * Rules that keep the ABI stable and simple (in the spirit of SLAMBench's API):
 * - Only C types cross the boundary: no C++ objects, exceptions or allocations owned by the other
 *   side. A plugin must not let a C++ exception escape any function of this table.
 * - Fields are only ever appended to structs; the host reads optional entries only when
 *   `struct_size` says they are there. Changing or removing a field bumps the ABI version.
 * - One instance is driven by one thread at a time (the runtime's SLAM thread); different
 *   instances may be used from different threads.
 * - Parameters travel as text ("name", "value") pairs; the host has already validated them
 *   against the plugin's own descriptions (range, type, choices) before calling start/apply.
 * - Images are tightly packed row-major arrays valid only for the duration of the call.
 * - Poses are camera-to-world 4x4 matrices in row-major order, metres.
 * - Functions that can fail return 0 on success and non-zero on failure, writing a one-line
 *   NUL-terminated reason into `error` (at most `error_size` bytes, including the NUL).
 */
#ifndef SLAMADAPT_SLAM_PLUGIN_ABI_H
#define SLAMADAPT_SLAM_PLUGIN_ABI_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define SLAMADAPT_PLUGIN_ABI_VERSION 1u
#define SLAMADAPT_PLUGIN_ENTRY_SYMBOL "slamadapt_plugin_entry"

/* Declares the entry point with default visibility in a plugin's source file. */
#if defined(__GNUC__)
#define SLAMADAPT_PLUGIN_EXPORT __attribute__((visibility("default")))
#else
#define SLAMADAPT_PLUGIN_EXPORT
#endif

typedef enum slamadapt_param_type {
  SLAMADAPT_PARAM_BOOL = 0,
  SLAMADAPT_PARAM_INT = 1,
  SLAMADAPT_PARAM_REAL = 2,
  SLAMADAPT_PARAM_CHOICE = 3
} slamadapt_param_type;

typedef enum slamadapt_apply_mode {
  SLAMADAPT_APPLY_LIVE = 0,     /* takes effect at the next frame, map kept */
  SLAMADAPT_APPLY_RESAMPLE = 1, /* the map is resampled at the next frame, pose kept */
  SLAMADAPT_APPLY_REINIT = 2    /* the pipeline re-initialises at the current pose */
} slamadapt_apply_mode;

typedef enum slamadapt_tracking_status {
  SLAMADAPT_TRACKING_OK = 0,
  SLAMADAPT_TRACKING_DEGRADED = 1,
  SLAMADAPT_TRACKING_LOST = 2
} slamadapt_tracking_status;

/* One parameter a plugin offers. All strings are owned by the plugin and live as long as the
 * instance that described them. */
typedef struct slamadapt_param_desc {
  const char* name;          /* identifier, e.g. "max_depth_m" */
  int32_t type;              /* slamadapt_param_type */
  double min;                /* inclusive range for INT / REAL */
  double max;
  const char* choices;       /* CHOICE: allowed values separated by '|', e.g. "icp|rgbd"; else NULL */
  const char* default_value; /* as text: "true", "7", "0.07", "icp" */
  int32_t apply;             /* slamadapt_apply_mode */
  const char* unit;          /* "m", "deg", "" */
  const char* doc;           /* one line */
} slamadapt_param_desc;

typedef struct slamadapt_param {
  const char* name;
  const char* value; /* text, as in slamadapt_param_desc::default_value */
} slamadapt_param;

/* One RGB-D frame. `intensity` and `depth_m` have width * height elements; depth 0 or NaN means
 * no measurement. `rgb` is optional (NULL or width * height * 3 bytes, R G B). */
typedef struct slamadapt_frame {
  double t_s;
  int64_t index;
  int32_t width;
  int32_t height;
  const uint8_t* intensity;
  const float* depth_m;
  const uint8_t* rgb;
  double fx, fy, cx, cy;
} slamadapt_frame;

#define SLAMADAPT_NOTE_SIZE 160

typedef struct slamadapt_track_result {
  double T_world_cam[16]; /* row-major 4x4, camera-to-world */
  int32_t status;         /* slamadapt_tracking_status */
  int32_t integrated;     /* non-zero when the frame was fused into the map */
  int32_t map_restarted;  /* non-zero when recovery started a new map */
  double preprocess_ms;
  double track_ms;
  double integrate_ms;
  double raycast_ms;
  double total_ms;
  char note[SLAMADAPT_NOTE_SIZE]; /* why degraded/lost; NUL-terminated, may be empty */
} slamadapt_track_result;

typedef struct slamadapt_plugin_api {
  uint32_t abi_version; /* SLAMADAPT_PLUGIN_ABI_VERSION the plugin was built with */
  uint32_t struct_size; /* sizeof(slamadapt_plugin_api) the plugin was built with */
  const char* name;     /* short pipeline name, e.g. "opencv-rgbd-odometry" */
  const char* description;

  /* Creates an instance; NULL on failure (reason in `error`). */
  void* (*create)(char* error, size_t error_size);
  void (*destroy)(void* instance);

  /* The parameters, `*count` entries; the array lives as long as the instance. */
  const slamadapt_param_desc* (*describe_params)(void* instance, size_t* count);

  /* (Re)starts with the full parameter set (every described parameter present) and the pose of
   * the first frame: empty map, tracking state reset. */
  int (*start)(void* instance, const slamadapt_param* params, size_t count,
               const double T_world_cam0[16], char* error, size_t error_size);

  /* Tracks (and maps) one frame. Bad frames are not failures: they come back with
   * status LOST/DEGRADED and a note. Non-zero only for a broken instance. */
  int (*process)(void* instance, const slamadapt_frame* frame, slamadapt_track_result* result);

  /* Applies the changed parameters before the next frame (only those listed change). */
  int (*apply_params)(void* instance, const slamadapt_param* params, size_t count, char* error,
                      size_t error_size);

  /* Optional (may be NULL): renders the predicted intensity and depth at a pose into caller-owned
   * arrays of width * height; returns the fraction of pixels predicted (0 when it cannot). */
  double (*render)(void* instance, const double T_world_cam[16], double fx, double fy, double cx,
                   double cy, int32_t width, int32_t height, uint8_t* intensity, float* depth_m);

  /* Optional (may be NULL): writes the map as a PLY point cloud or mesh. */
  int (*export_map)(void* instance, const char* ply_path, char* error, size_t error_size);
} slamadapt_plugin_api;

typedef const slamadapt_plugin_api* (*slamadapt_plugin_entry_fn)(uint32_t host_abi_version);

#ifdef __cplusplus
}
#endif

#endif /* SLAMADAPT_SLAM_PLUGIN_ABI_H */
