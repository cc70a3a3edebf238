// Status propagation macros. Abseil 20220623 (Debian 12) ships absl::Status but not the
// RETURN_IF_ERROR / ASSIGN_OR_RETURN macros, so they are defined here, once.
#ifndef RMARL_BASE_STATUS_MACROS_H_
#define RMARL_BASE_STATUS_MACROS_H_

#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

// Evaluates `expr` (an absl::Status); returns it from the enclosing function if not OK.
#define RMARL_RETURN_IF_ERROR(expr)                \
  do {                                             \
    ::absl::Status rmarl_status_ = (expr);         \
    if (!rmarl_status_.ok()) return rmarl_status_; \
  } while (0)

#define RMARL_STATUS_CONCAT_INNER_(a, b) a##b
#define RMARL_STATUS_CONCAT_(a, b) RMARL_STATUS_CONCAT_INNER_(a, b)

// `lhs = value of expr` where expr is an absl::StatusOr<T>; returns its status if not OK.
#define RMARL_ASSIGN_OR_RETURN(lhs, expr) \
  RMARL_ASSIGN_OR_RETURN_IMPL_(RMARL_STATUS_CONCAT_(rmarl_statusor_, __LINE__), lhs, expr)

#define RMARL_ASSIGN_OR_RETURN_IMPL_(statusor, lhs, expr)  \
  auto statusor = (expr);                                  \
  if (!statusor.ok()) return std::move(statusor).status(); \
  lhs = *std::move(statusor)

#endif  // RMARL_BASE_STATUS_MACROS_H_
