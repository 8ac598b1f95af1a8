#include "exec/exit_status.hpp"

#include "base/errors.hpp"

namespace bipedmc {

int exit_status(const std::exception_ptr& error) {
  if (!error) return kExitOk;
  try {
    std::rethrow_exception(error);
  } catch (const UsageError&) {
    return kExitBadInput;
  } catch (const InputError&) { // StudyError
    return kExitBadInput;
  } catch (const RefusalError&) { // CampaignRefused, DesignError, DesignRefused, OutputExists
    return kExitBadInput;
  } catch (const OutputError&) {
    return kExitIoError;
  } catch (...) {
    return kExitIoError;
  }
}

} // namespace bipedmc
