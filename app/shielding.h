#pragma once
#include <string>
#include <vector>

namespace icedem::app {
// `icedem shielding RIG_RUN --reference RUN ...`: each leg's shielding ratio, its horizontal
// load in the rig against the same leg alone in the same ice (a run made with
// `icedem run SCENE --only-leg NAME`), over the time both runs cover. Writes shielding.csv
// (moving-window ratios) and shielding.json into RIG_RUN and adds a "shielding" block to
// its summary.json. `from` > 0 starts the compared range there (e.g. after a leg's first impact
// on the sheet's straight edge, which a rig's rear leg does not see).
int shielding(const std::string& rig, const std::vector<std::string>& references, double window, double from = 0);
}  // namespace icedem::app
