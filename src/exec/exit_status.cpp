#include "exec/exit_status.hpp"

#include "campaign/campaign_file.hpp"
#include "control/lyapunov_design.hpp"
#include "exec/errors.hpp"
#include "io/study_file.hpp"

namespace bipedmc {

int exit_status(const std::exception_ptr& error) {
  if (!error) return kExitOk;
  try {
    std::rethrow_exception(error);
  } catch (const UsageError&) {
    return kExitBadInput;
  } catch (const InputError&) {
    return kExitBadInput;
  } catch (const CampaignRefused&) { // before RefusalError: it may derive from it (no -Wexceptions then)
    return kExitBadInput;
  } catch (const RefusalError&) {
    return kExitBadInput;
  } catch (const StudyError&) {
    return kExitBadInput;
  } catch (const DesignError&) { // the study's gains cannot satisfy (20): a refusal of the input
    return kExitBadInput;
  } catch (const OutputError&) {
    return kExitIoError;
  } catch (...) {
    return kExitIoError;
  }
}

} // namespace bipedmc
