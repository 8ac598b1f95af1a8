// `bipedmc verify FILE` (issue #31): is a bipedmc HDF5 file sound?  Two parts:
//
// * checksums: every object read whole (io/hdf5_scan.hpp); in a file of the 1.10 format a
//   damaged byte fails its checksum.  A file of the earliest format cannot be checked so: it
//   is said in a note, and only the consistency below can find damage in it.
// * consistency: the build recorded (root attributes tool, version; isa, absent = generic);
//   the stored study parsing, and matching its hash (study_hash, when stored); for a campaign
//   file: N (samples) against every per-sample dataset's rows, each metric's shape against
//   the metric table, the status codes and their names (codes) against this version's, every
//   done status against its row's pattern of missing metrics (ok: every metric but
//   failure_time a number, failure_time NaN, no message; failed: a message; a pending row may
//   hold the values of a write stopped before its status), `complete` = 1 only without pending
//   rows, every sampled point (/samples) inside the
//   study's box, and /worst_case: its counts (runs, sampled_failures against /samples), start
//   samples and corners in range, status codes, and every corner and best point inside the box.
#pragma once

#include <string>
#include <vector>

#include "io/hdf5_scan.hpp"

namespace bipedmc {

/// What verify_file found.
struct FileVerification {
  std::string path;
  std::string kind; ///< root attribute kind ("campaign", "tune", ...; "" for a simulation file)
  H5Scan scan;      ///< what the full read read
  /// One line per problem ("/samples/status: sample 12: code 63744 is not one of the 9 codes").
  std::vector<std::string> findings;
  /// What the verification could not check ("cannot be checked for damage: earliest format").
  std::vector<std::string> notes;
  bool sound() const { return findings.empty(); }
};

/// Verifies the file at `path`.  Throws InputError when it cannot be opened as an HDF5 file or
/// its root group cannot be read (unreadable: exit 2); everything else is a finding.
FileVerification verify_file(const std::string& path);

/// verify_file, for a command about to use `path` as input (merge, campaign --resume): throws
/// InputError ("<path> is damaged (bipedmc verify <path>: N findings): <first finding>") when
/// it is not sound.  A missing file or one that is not HDF5 is left to the caller's own open
/// (which says what it expected).
void require_sound_file(const std::string& path);

} // namespace bipedmc
