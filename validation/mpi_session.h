// MPI for campaigns (validation/campaign_run.h): on when a launcher started the process (mpirun,
// srun: OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK set), else one process without MPI. Rank 0
// runs a dispatcher thread beside its own trials, so the library is initialised with
// MPI_THREAD_SERIALIZED and every MPI call of this class (Abort's included) holds one mutex: no
// two threads are ever inside MPI at once. Every call under the mutex returns at once (the
// sends and receives are non-blocking, their completion polled by MPI_Test).
#pragma once

#include <mpi.h>

#include <atomic>
#include <mutex>
#include <string>
#include <vector>

namespace panoptes::validation {

class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  bool active() const { return active_; }
  int rank() const { return rank_; }
  int size() const { return size_; }
  int local_size() const { return local_size_; }  // ranks on this node

  // A barrier that sleeps while it waits (a blocking MPI call spins a core a working rank needs).
  void Barrier();
  // Rank 0's dispatcher (run on its own thread): answers every other rank's request with the
  // next of `todo` (taken through `next`, which rank 0's own loop shares; -1: none left) until
  // each has been told to stop.
  void Dispatch(const std::vector<int>& todo, std::atomic<size_t>* next);
  // A rank other than 0: the next trial from the dispatcher, -1 when none is left.
  int RequestTrial();
  // A failure on one rank ends every rank (the others would wait forever): the message on
  // stderr as a one-line error, then MPI_Abort (or exit without MPI).
  [[noreturn]] void Abort(const std::string& message, int code);

 private:
  // Polls a request to completion, the mutex held only inside each MPI_Test.
  void Wait(MPI_Request* r, MPI_Status* status = MPI_STATUS_IGNORE);
  std::mutex mpi_;
  bool active_ = false;
  int rank_ = 0, size_ = 1, local_size_ = 1;
};

}  // namespace panoptes::validation
