#include "validation/mpi_session.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>

namespace panoptes::validation {
namespace {
constexpr int kTagRequest = 1, kTagTrial = 2;
}  // namespace

MpiSession::MpiSession() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) active_ = true;
  if (!active_) return;
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
  if (provided < MPI_THREAD_SERIALIZED) {
    std::fprintf(stderr, "panoptes: error: campaign: the MPI library does not provide MPI_THREAD_SERIALIZED\n");
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  MPI_Comm local;
  MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &local);
  MPI_Comm_size(local, &local_size_);
  MPI_Comm_free(&local);
}

MpiSession::~MpiSession() {
  if (active_) MPI_Finalize();
}

void MpiSession::Wait(MPI_Request* r, MPI_Status* status) {
  for (;;) {
    int done = 0;
    {
      std::lock_guard<std::mutex> lock(mpi_);
      MPI_Test(r, &done, status);
    }
    if (done) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void MpiSession::Barrier() {
  if (!active_) return;
  MPI_Request r;
  {
    std::lock_guard<std::mutex> lock(mpi_);
    MPI_Ibarrier(MPI_COMM_WORLD, &r);
  }
  Wait(&r);
}

void MpiSession::Dispatch(const std::vector<int>& todo, std::atomic<size_t>* next) {
  for (int stopped = 0; stopped < size_ - 1;) {
    int dummy = 0;
    MPI_Request r;
    MPI_Status st;
    {
      std::lock_guard<std::mutex> lock(mpi_);
      MPI_Irecv(&dummy, 1, MPI_INT, MPI_ANY_SOURCE, kTagRequest, MPI_COMM_WORLD, &r);
    }
    Wait(&r, &st);
    const size_t i = (*next)++;
    const int trial = i < todo.size() ? todo[i] : -1;
    MPI_Request sent;
    {
      std::lock_guard<std::mutex> lock(mpi_);
      MPI_Isend(&trial, 1, MPI_INT, st.MPI_SOURCE, kTagTrial, MPI_COMM_WORLD, &sent);
    }
    Wait(&sent);
    if (trial < 0) ++stopped;
  }
}

int MpiSession::RequestTrial() {
  int dummy = 0, trial = -1;
  MPI_Request sent, r;
  {
    std::lock_guard<std::mutex> lock(mpi_);
    MPI_Isend(&dummy, 1, MPI_INT, 0, kTagRequest, MPI_COMM_WORLD, &sent);
    MPI_Irecv(&trial, 1, MPI_INT, 0, kTagTrial, MPI_COMM_WORLD, &r);
  }
  Wait(&sent);
  Wait(&r);
  return trial;
}

void MpiSession::Abort(const std::string& message, int code) {
  std::fprintf(stderr, "panoptes: error: %s\n", message.c_str());
  if (active_) {
    mpi_.lock();  // never released: the process ends inside MPI_Abort
    MPI_Abort(MPI_COMM_WORLD, code);
  }
  std::exit(code);
}

}  // namespace panoptes::validation
