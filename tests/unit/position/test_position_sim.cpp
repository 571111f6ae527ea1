// Scenes of the cell simulator (tools/sim) on which the positioning once failed, detected with
// the cell.yaml the simulator writes: a scene succeeds when every pickable box is found within
// the handling tolerance (5 mm, 1 degree, z 5 mm) and no other box is.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <vector>

#include "config/cell_config.h"
#include "pipeline/detector.h"
#include "pipeline/truth_match.h"
#include "tools/sim/simulator.h"

namespace pv {
namespace {

// Whether the scene succeeds as `pickvision eval` counts it; otherwise what is left over.
::testing::AssertionResult sceneSucceeds(const std::vector<TruthObject>& truth, const std::vector<Detection>& found,
                                         const std::vector<ModelConfig>& models) {
  const std::vector<TruthPair> pairs = matchToTruth(found, truth, models, TruthTolerance{});
  if (pairs.size() == truth.size() && pairs.size() == found.size()) return ::testing::AssertionSuccess();
  std::vector<char> usedD(found.size(), 0), usedT(truth.size(), 0);
  for (const TruthPair& p : pairs) usedD[p.det] = usedT[p.truth] = 1;
  ::testing::AssertionResult r = ::testing::AssertionFailure();
  for (size_t j = 0; j < truth.size(); ++j)
    if (!usedT[j]) r << " missed " << truth[j].model << " at " << truth[j].x << ", " << truth[j].y << ", rz " << truth[j].rz << ";";
  for (size_t i = 0; i < found.size(); ++i)
    if (!usedD[i]) r << " false " << found[i].model << " at " << found[i].x << ", " << found[i].y << ", rz " << found[i].rz << ";";
  return r;
}

// The simulator of a seed, the cell.yaml it writes and a detector for the cell's first job;
// `detector` is null when any of them could not be made (the test has failed then).
struct SimulatedCell {
  explicit SimulatedCell(std::uint64_t seed) {
    sim::SimulatorOptions o;
    o.seed = seed;
    auto s = sim::CellSimulator::create(o);
    EXPECT_TRUE(s) << s.error().describe();
    if (!s) return;
    sim.emplace(std::move(*s));
    auto c = parseCellConfig(sim->cellYaml(), "cell.yaml");
    EXPECT_TRUE(c) << c.error().describe();
    if (!c) return;
    cell.emplace(std::move(*c));
    auto d = Detector::create(*cell, sim->calibration(), cell->jobs.front());
    EXPECT_TRUE(d) << d.error().describe();
    if (d) detector = std::move(*d);
  }
  std::optional<sim::CellSimulator> sim;
  std::optional<CellConfig> cell;
  std::unique_ptr<Detector> detector;
};

// What the detector finds in scene `index`; its truth in `truth` when asked for.
std::vector<Detection> detectScene(SimulatedCell& cell, int index, std::vector<TruthObject>* truth = nullptr) {
  if (!cell.detector) return {};
  const SceneBundle b = cell.sim->render(index);
  EXPECT_TRUE(b.truth);
  if (truth && b.truth) *truth = *b.truth;
  auto result = cell.detector->detect(b.left, b.right, b.gray);
  EXPECT_TRUE(result) << result.error().describe();
  return result ? result->objects : std::vector<Detection>{};
}

// How many of the scenes succeed; each failure is printed. (The scenes are ones that once
// failed, so they lie near the tolerance: another CPU's OpenCV kernels may move one across.)
int scenesSucceeding(std::uint64_t seed, const std::vector<int>& scenes) {
  SimulatedCell cell(seed);
  if (!cell.detector) return 0;
  int ok = 0;
  for (int index : scenes) {
    std::vector<TruthObject> truth;
    const std::vector<Detection> found = detectScene(cell, index, &truth);
    const ::testing::AssertionResult r = sceneSucceeds(truth, found, cell.cell->models);
    if (r)
      ++ok;
    else
      std::printf("seed %llu scene %d: %s\n", static_cast<unsigned long long>(seed), index, r.message());
  }
  return ok;
}

// A box turned 1-2 degrees against straight neighbours: the flank of the dark core of the gap
// between them runs parallel to the neighbour, a pixel or two outside the box's side, with the
// polarity of the box's own edge. The box keeps its own angle.
TEST(PositionOnSimulatedCell, ABoxTurnedAgainstItsNeighboursKeepsItsAngle) {
  EXPECT_GE(scenesSucceeding(2026, {636, 675}) + scenesSucceeding(303, {32, 156}), 3);  // of 4
}

// A box turned 1-2 degrees in a row of boxes: where the wedge of gap to the next box opens,
// the layer below shows through it, as bright as the box, and beyond the box's short side the
// bright region ends on a straight edge turned a degree or more from the side. The long
// sides, straight strong edges against a dark gap, give the angle. (All 8 failed while the
// caliper's turn summed edge magnitudes.)
TEST(PositionOnSimulatedCell, TheLongSidesOfATurnedBoxGiveItsAngle) {
  EXPECT_GE(scenesSucceeding(4242, {74, 289, 445, 683, 743, 821, 888}) + scenesSucceeding(2026, {677}), 7);  // of 8
}

// Rows of boxes pressed together, each also seen as faces offset by half a box, all scoring
// 1.00: the first round kept an offset face, its true neighbour was dropped, and the rounds
// after it found the rest of the true row. Faces dropped in a round compete
// again in the later ones, and the row with more faces wins.
TEST(PositionOnSimulatedCell, ARowOfTrueFacesWinsOverTheRowOffsetByHalfABox) {
  EXPECT_EQ(scenesSucceeding(4242, {508}), 1);
}

// A face offset by half a box between two true faces scores 1.00; one of the true faces,
// seen in part, 0.80: the two replace it (at least 75 % of its score each).
TEST(PositionOnSimulatedCell, TwoTrueFacesReplaceTheFaceOffsetBetweenThem) {
  EXPECT_EQ(scenesSucceeding(4242, {524}), 1);
}

// A side against a lower surface of the box's own brightness (the layer below, the floor) has
// no edge in the gray image; in the random-dot pair the surface steps down from the box's
// plane there, and the side is measured on that step. In scene 175 two boxes of a middle row
// each have such a side beside a gap, with the far flank of the gap on their other side.
TEST(PositionOnSimulatedCell, ASideWithoutAnEdgeIsMeasuredOnItsStep) {
  EXPECT_GE(scenesSucceeding(2026, {327}) + scenesSucceeding(4242, {175}) + scenesSucceeding(303, {189}), 2);  // of 3
}

// A face against a floor of its brightness on one short side, a gap with the layer below
// showing through it bright on the other: that strip's outer edge and a weak edge inside the
// face made a pair of the model's size, 5.6 mm off. Its steps put the face back.
TEST(PositionOnSimulatedCell, AFaceOnTheWrongPairOfEdgesMovesToItsSteps) {
  EXPECT_EQ(scenesSucceeding(2026, {780}), 1);
}

// A face with one side of the other polarity (beside something brighter than itself), moved
// by its steps: that side keeps its edge of either polarity (it lost it when only the face's
// own polarity counted, and the face was missed).
TEST(PositionOnSimulatedCell, ASideOfTheOtherPolarityKeepsItsEdgeWhenTheStepsMoveTheFace) {
  EXPECT_EQ(scenesSucceeding(9001, {47}), 1);
}

// Faces measured beyond their box's side by more than the steps' near search (10 px either
// way; it was 8): in scene 787 of seed 5151 a face 36 mm off, on a label's edge and the edge
// of the layer below, whose rim inside that side lies off its plane: the step is found deeper
// inside and the face moves onto it; in scene 949 a face 5 mm off whose step lay 7.5 px
// inside its side. In scene 749 of seed 9001 a face against a pallet's boards on one side,
// with no edge on the other: the similarity put it more than 12 px across, on a board's edge;
// the step of that side, deeper inside, moves it back. In scene 480 of seed 8484 a box alone on
// its layer, whose face was put 20 px off along its length over its side wall seen beside it:
// the correlation at the step deeper inside falls over 1-2 px, and the deeper search takes that.
TEST(PositionOnSimulatedCell, AFaceBeyondItsBoxMovesOntoTheStepInside) {
  EXPECT_EQ(scenesSucceeding(5151, {787, 949}) + scenesSucceeding(9001, {749}) + scenesSucceeding(8484, {480}), 4);
}

// Faces beside a gap with the layer below showing through it bright, against a side of low
// contrast: the caliper's pair of the model's size (1.4-1.9 % long) had that side on the far
// flank of the gap, and the face lay 5-7 mm off along that axis (3131/198 is of a set
// generated after the change). The side's step lay 9 px inside it, where neither search saw
// it: the near one (10 px either way) finds a step only after a run of 2 px on the plane
// inside the range, and the deeper one only where the rim 10 px in is not on the plane. The
// near search reaches those 2 px further (either way), and the face moves onto its steps.
TEST(PositionOnSimulatedCell, AStepJustInsideTheNearSearchIsFound) {
  EXPECT_EQ(scenesSucceeding(8484, {25}) + scenesSucceeding(6262, {561}) + scenesSucceeding(3131, {198}), 3);
}

// A box alone on the layer below's boxes of its brightness, whose face S put 18 mm off along
// its length: one side 15 px inside the box, the other 11-12 px beyond it. The rim 10 px
// inside that side correlated 0.7 in two of its four parts (the step's own fall, not the
// face's plane): the deeper search now starts where the rim is not on the plane (below 0.8)
// rather than off it (below 0.5), and the face moves onto its step.
TEST(PositionOnSimulatedCell, ARimNotOnThePlaneStartsTheDeeperSearch) {
  EXPECT_EQ(scenesSucceeding(1717, {886}), 1);
}

// Faces 1.3-2.8 degrees off their box's angle, on a neighbour's straight edge or the flank of
// a wedge of gap: their steps drift along the sides. Turned by the steps' turn and measured
// again at that angle, they lie on their boxes.
TEST(PositionOnSimulatedCell, AFaceTurnedAgainstItsBoxIsTurnedByItsSteps) {
  EXPECT_GE(scenesSucceeding(2026, {21}) + scenesSucceeding(4242, {291, 301}) + scenesSucceeding(9001, {689}), 3);  // of 4
}

// A face beside something brighter than itself (a bright strip in the gap, light wrapping):
// at half resolution the narrow dark line between them blurs away and the side shows the
// other polarity, so S of the face's own polarity stays at 0.5-0.6 although every side has
// its edge at full resolution. Counted with either polarity S reaches the threshold, and the
// sides and steps decide. Scene 183 of seed 303 held a false face that a lower threshold
// alone let through; it stays out.
TEST(PositionOnSimulatedCell, AFaceWithASideOfTheOtherPolarityAtHalfResolutionIsMeasured) {
  EXPECT_GE(scenesSucceeding(9001, {805}) + scenesSucceeding(5151, {115, 700, 937}), 3);  // of 4
  EXPECT_EQ(scenesSucceeding(303, {183}), 1);
}

// A box on a pallet's boards, which are brighter than its face along most of its outline: S of
// the face's own polarity 0.39, counted with either polarity 0.75. It goes on to the caliper
// from S 0.35 (it was 0.45).
TEST(PositionOnSimulatedCell, AFaceMostlyOfTheOtherPolarityIsMeasured) {
  EXPECT_EQ(scenesSucceeding(9595, {274}), 1);
}

// Two boxes on a pallet's boards, their S of their own polarity 0.43 and 0.56 and with either
// polarity 0.74 and 0.72, and one or two sides with no edge of either polarity (boards and
// board gaps of the face's brightness). Those sides are on their steps: a face that goes on
// with a side of the other polarity may have sides on steps, as any face may.
TEST(PositionOnSimulatedCell, AFaceWithASideOfTheOtherPolarityMayHaveASideOnItsStep) {
  EXPECT_EQ(scenesSucceeding(1717, {167}), 1);
}

// Boxes at a pallet's edge whose faces S put 31 and 37 mm off, turned 1.8 and 3.5 degrees
// against them, one side out over a gap between two boards. Deeper inside, that side's step
// lies 20.1, 20.8 and 22.2 px in (and 22.1, 25.7, 26.9): the parts drift along the side, as
// they do for a face turned against its box, and did not agree within 1 px. In the deeper
// search, parts on a straight line (within 1 px, drifting by at most 6 degrees) now give the
// step at the side's middle.
TEST(PositionOnSimulatedCell, TheStepsOfAFaceTurnedAgainstItsBoxMayDrift) {
  EXPECT_EQ(scenesSucceeding(4545, {240}) + scenesSucceeding(9595, {880}), 2);
}

// A box with a dark print band along its length, whose edge runs across the whole face at
// 0.31 of its width: the seam check took it for the gap between two boxes. The box stands
// alone on its layer in the range image, so there is no neighbour of its height to share a
// seam with; the seam check is left out for a face on such a box (the check for smaller
// boxes side by side stays). 9595/194 holds a face of a box alone that reaches 42 mm beyond
// it over a white floor marking, with the box's edge across it: the rim inside its side is
// off the face's plane, so it is checked, and stays out.
TEST(PositionOnSimulatedCell, ABoxAloneOnItsLayerHasNoSeam) {
  EXPECT_EQ(scenesSucceeding(6262, {857}), 1);
  EXPECT_EQ(scenesSucceeding(9595, {194}), 1);
}

// A box whose face S put 14 mm off along its length, with no edge on one end (a bright strip
// beyond it). Moved across onto the other end's step 11.5 px deeper inside, the end without
// edge lies on its step, but the correlation falls there over 1.5 px (the box's side wall
// seen beside it), as the deeper search allows and the near one did not.
TEST(PositionOnSimulatedCell, AFaceMovedOntoItsStepMayHaveASlowFallOnTheOtherSide) {
  EXPECT_EQ(scenesSucceeding(1717, {38}), 1);
}

// A face 8.4 mm off along its length, measured 2.5 % long on the far flank of a strip beyond
// one end: that end's step lies 10.5 px inside it. The near search (10 px, with the 2 px run
// before a step) and the deeper one (from 10 px in, with the 1 px run after a step) both
// missed it; the deeper search now reaches past 10 px by that run and a sample.
TEST(PositionOnSimulatedCell, AStepJustBeyondTheNearSearchIsFoundDeeper) {
  EXPECT_EQ(scenesSucceeding(5656, {887}), 1);
}

// Faces 2.3 and 2.9 degrees off their box whose sides' step turns do not all agree within
// 1 degree: on 6767/761 three sides give 1.9-2.5 degrees and the fourth 0.3; on 8484/379 a
// long side gives 3.7 and the short ones 2.7 and 2.2. Three sides that agree outvote the
// fourth, two perpendicular ones the third. Not two parallel ones: the short sides' steps may
// both drift along a face that lies on its box (7373/790 broke once so). Nor in the passes
// after the first turn: 6262/331, 0.5 degrees off and turned 0.8 by its steps, then had sides
// giving 0.1, 0.4 and 1.1 degrees more; turned on by two of them it ended 1.2 degrees off.
TEST(PositionOnSimulatedCell, SidesWhoseStepTurnsAgreeOutvoteTheRest) {
  EXPECT_EQ(scenesSucceeding(6767, {761}) + scenesSucceeding(8484, {379}), 2);
  EXPECT_EQ(scenesSucceeding(7373, {790}) + scenesSucceeding(6262, {331}), 2);
}

// A box600 alone on its layer over boxes of its brightness, put 10.6 mm off along its length by
// S, neither end with an edge: one end's step lay 7.7 px out, the other's 10.5 px in, whose
// on-plane run began beyond the step search's 12 px. That search, as the near one, now
// reaches 2 px further, the run a step needs before it. (A box300 inside it was taken instead.)
TEST(PositionOnSimulatedCell, AStepAtTheEndOfTheSearchHasItsRunInRange) {
  EXPECT_EQ(scenesSucceeding(1212, {332}), 1);
}

// A box alone on its layer, 1.6 degrees off, one side against a pallet's bright boards: turned
// by its steps, that side's edge is of the other polarity, and the turned face is measured
// with either polarity, as the face alone is (eitherPolarity).
TEST(PositionOnSimulatedCell, ABoxAloneTurnedByItsStepsIsMeasuredWithEitherPolarity) {
  EXPECT_EQ(scenesSucceeding(6767, {340}), 1);
}

// A box alone on its layer on a pallet's boards, darker than the boards along most of its
// outline: S of its own polarity 0.48 at best, 20 mm off on the boards' edges. Searched again
// with either polarity (S 0.99 at its box), it is found.
TEST(PositionOnSimulatedCell, ABoxAloneDarkerThanItsGroundIsSearchedWithEitherPolarity) {
  EXPECT_EQ(scenesSucceeding(3434, {165}), 1);
}

// A box on a pallet's boards whose face S put 0.9 degrees off: measured from there, the
// caliper turned it 1.4 degrees further off and one side kept 0.23 of its edge. Measured from
// 0.3 degrees back, every side has its edge, and the steps turn the face onto its box.
TEST(PositionOnSimulatedCell, AFaceWithOneSidePartlyOnItsEdgeIsMeasuredFromNearbyAngles) {
  EXPECT_EQ(scenesSucceeding(1212, {451}), 1);
}

// A row of three boxes pressed together at a layer's edge: the extraction put the last box's
// candidate 34-39 mm off (the range image reaches beyond the row's end), and a face offset by
// half a box, its sides on the two boxes' flap seams, beat the middle box (S 0.92 against
// 0.85; 0.99 against 0.97). The face beyond the one that lost is proposed, found, and the two
// replace the offset face.
TEST(PositionOnSimulatedCell, TheFaceBeyondOneThatLostToAnOffsetFaceIsProposed) {
  EXPECT_EQ(scenesSucceeding(1717, {151}) + scenesSucceeding(1357, {256}), 2);
}

// A box whose side lies against the rim of the layer below, which is as bright as the box
// and ends on the floor: S put the face 17 mm off onto the rim's far edge, and its other side
// has no edge. That side's step, 10.9 px out, moves the face; its side on the rim has no edge
// where the model's size puts it, and its own step lies 13.5 px in, beyond the step search
// around its line. Searched around where the size puts it, the step is found.
TEST(PositionOnSimulatedCell, TheStepOfASideOnARimIsSearchedWhereTheSizePutsIt) {
  EXPECT_EQ(scenesSucceeding(2468, {370}), 1);
}

// Boxes at the end of a row or a pallet's edge, one side against the layer below or the floor
// of their brightness and one against a white floor marking: S of their own polarity 0.52-0.59.
// Their silhouettes' outlines lie on the layer boundary along 0.71-0.82 of them, and from 0.7
// S may be as low as a face alone's. (8642/920: two boxes side by side, both missed; with the
// first found, its neighbour's proposal finds the second. 8642/846: a box beside its
// neighbour, two sides against the layer below, outline 0.71, S 0.59.)
TEST(PositionOnSimulatedCell, ABoxMostlyOutlinedByTheRangeImageNeedsTheLowerScore) {
  EXPECT_EQ(scenesSucceeding(8642, {920, 345, 846}) + scenesSucceeding(9753, {194}), 4);
}

// A box600 with one side against a white floor marking that covers only part of it: that side
// has its own polarity's edge along 0.12 of it and the other polarity's along 0.57, and the
// marking's saturated dots give no step. Counted with either polarity the side is on an edge
// along 0.65 of it, and the face is measured with either polarity.
TEST(PositionOnSimulatedCell, ASidePartlyBesideSomethingBrighterHasItsEdgeOfEitherPolarity) {
  EXPECT_EQ(scenesSucceeding(1357, {374}), 1);
}

// A box at the end of a row whose extraction candidate lay 44 mm off: S's peak in the
// candidate's window was 0.53, at its edge, and the sides moved the face onto its box. Its
// score is S where it was measured (0.99), not at that peak.
TEST(PositionOnSimulatedCell, AFaceScoresItsSimilarityWhereItWasMeasured) {
  const Detection* box = nullptr;
  SimulatedCell cell(8642);
  const std::vector<Detection> found = detectScene(cell, 404);
  for (const Detection& d : found)
    if (std::hypot(d.x - 475.6, d.y - 200.0) < 5) box = &d;
  ASSERT_NE(box, nullptr) << "no box found at 475.6, 200.0 in scene 404 of seed 8642";
  EXPECT_GE(box->score, 0.9);
}

// Boxes near the point below the left camera, turned 1-1.5 degrees against their neighbours:
// the wedges of gap beside them show the layer below, as bright as the face, and the caliper's
// sides followed the neighbours' dark walls beyond the wedges. No step there passes
// sideSteps' test of a sharp fall (the plane's correlation falls over a pixel or two, and
// beyond a narrow wedge the neighbour's top is on the plane again); the lines through the
// ends of the plane's run along the sides turn the faces onto their boxes.
TEST(PositionOnSimulatedCell, ABoxBesideWedgesOfGapBelowTheCameraIsTurnedByItsStepLines) {
  EXPECT_EQ(scenesSucceeding(3333, {405}) + scenesSucceeding(4444, {862}) + scenesSucceeding(2222, {595}), 3);
}

// Boxes at the point below the left camera, turned 1-2 degrees against their neighbours: the
// gray image has an edge along parts of the sides only, and the caliper took the neighbours'
// (1111/824: 2.01 degrees off, 1717/304: 1.57, 6969/732: 1.04, 1212/236: 1.99). Their steps'
// sides agreed on no turn, nor did the lines (1212/236's turned it too little to be kept).
// Along each side the parts' steps lie at one offset only at the box's angle: the turn where
// most of them do turns the faces onto their boxes. A part's step may come and go with a
// quarter of a degree: 1111/97, a face at its box's angle with 5 of 8 parts there, 10 of 13 a
// degree off and 10 a quarter of a degree off, stays.
TEST(PositionOnSimulatedCell, ABoxBelowTheCameraTurnsToWhereItsStepsLieAlongItsSides) {
  EXPECT_EQ(scenesSucceeding(1111, {824, 97}) + scenesSucceeding(1717, {304}) + scenesSucceeding(6969, {732}) +
                scenesSucceeding(1212, {236}),
            5);
}

// Away from the point below the camera a side wall lies beyond each side, with its edge in the
// gray image, and the step lines are less sure than the caliper: taken there they turned
// faces on their boxes 1.0-1.3 degrees off. 1111/148 and 3333/218: faces with fewer than two
// sides over a gap the camera looks down; 4444/682: a box400 with two such sides, whose turn
// came from the lines of its two other sides; 5656/628: a face at the point below the camera
// turned by the lines of its two short sides, kept by its steps' scatter while its lines
// after the turn had fewer than two sides. Each failed while the lines were taken there.
TEST(PositionOnSimulatedCell, StepLinesTurnNoFaceWithoutSidesOverGapsThatAgree) {
  EXPECT_EQ(scenesSucceeding(1111, {148}) + scenesSucceeding(3333, {218}) + scenesSucceeding(4444, {682}) +
                scenesSucceeding(5656, {628}),
            4);
}

// 4545/213: the steps turned a face 1.0 degrees off onto its box, but had too few parts
// after the turn to show that they lie straighter; the lines along its sides do. 5555/715:
// the steps turned a face onto its box, and the measurement anew at trial angles
// (remeasureTurned) turned it back 1 degree onto its neighbours' edges, where the lines
// show it turned; it stays.
TEST(PositionOnSimulatedCell, TheStepLinesConfirmATurnAndRefuteATurnBack) {
  EXPECT_EQ(scenesSucceeding(4545, {213}) + scenesSucceeding(5555, {715}), 2);
}

// Faces the steps (2222/804) or the lines (6767/117) turned by 1.2 degrees onto their boxes,
// where one short side beside a narrow wedge of gap has an edge along part of it only: at the
// new angle the caliper found no pair on that axis, and the faces stayed 1.7 and 1.2 degrees
// off. That axis is measured from its other side's edge or step and the model's size.
TEST(PositionOnSimulatedCell, AFaceTurnedByItsStepsIsMeasuredOnTheAxisTheCaliperLeft) {
  EXPECT_EQ(scenesSucceeding(2222, {804}) + scenesSucceeding(6767, {117}), 2);
}

// 7777/492: measured on one axis, a face 1 degree off its box was measured anew at trial
// angles onto it (remeasureTurned); the point-wise fit that followed turned it back by 1 degree
// onto print and rims. After a measurement anew the fit may turn a face by half a degree at most.
TEST(PositionOnSimulatedCell, TheFitDoesNotTurnBackAFaceMeasuredAnew) {
  EXPECT_EQ(scenesSucceeding(7777, {492}), 1);
}

// 7777/660: a box at a pallet's corner, two sides against a floor of its brightness; S put it
// 2.8 degrees off, where the caliper paired neither axis and every side had an edge along
// 0.45-0.69 of it. Measured anew at trial angles (it was not, measured on no axis), it pairs
// both axes on its box with every side's edge along 0.96 of it or more.
TEST(PositionOnSimulatedCell, AFaceMeasuredOnNoAxisIsMeasuredAnewAtTrialAngles) {
  EXPECT_EQ(scenesSucceeding(7777, {660}), 1);
}

// Boxes at a pallet's edge with boards brighter than them beside two sides (7373/716,
// 2468/68): S of their own polarity is 0.39-0.43 on them and peaks at 0.55-0.58 9-35 mm off,
// where the boards' edges take the places of their sides, and no side there has support. S
// of either polarity peaks at 0.92-0.96 on them; measured from that peak with either
// polarity, they lie on their boxes.
TEST(PositionOnSimulatedCell, AFaceWhoseOwnPolarityPeaksOffItIsPlacedByEitherPolarity) {
  EXPECT_EQ(scenesSucceeding(7373, {716}) + scenesSucceeding(2468, {68}), 2);
}

// 4747/903: a box at a pallet's corner, a label's lower edge in line with a row of print of
// the same polarity along its whole length, 0.25-0.31 of its width from its centre line: the
// seam check took it for the gap between two boxes. The side beyond it is on its step, 40-50
// mm away: no box ends so narrow.
TEST(PositionOnSimulatedCell, ALineThatLeavesAStripNarrowerThanAnyBoxIsNoSeam) {
  EXPECT_EQ(scenesSucceeding(4747, {903}), 1);
}

// 5858/318: a face 630 mm from the point below the left camera along its short sides, whose
// gaps that camera sees along their length at a slant: the lines where its sides leave its
// plane turned it 1.1 degrees off the angle the caliper had right. They count only where that
// point lies beside a side (or at most as far beyond its ends as it may lie across it).
TEST(PositionOnSimulatedCell, TheLinesOfASideSeenFromFarBeyondItsEndTurnNothing) {
  EXPECT_EQ(scenesSucceeding(5858, {318}), 1);
}

// 6969/342: a box alone on a pallet's boards. A face 61 mm off it, its far side on a board's
// edge and its near one on a label's, outscored the box's own face (S 0.68 against 0.56). The
// rim inside that far side is off the face's plane 10 and 25 px in: the face reaches beyond
// its box.
TEST(PositionOnSimulatedCell, AFaceThatReachesBeyondItsBoxIsRejected) {
  EXPECT_EQ(scenesSucceeding(6969, {342}), 1);
}

// 5555/371: a 400x300 face whose line across its middle, where two 300x200 boxes side by side
// would have their gap, holds edges along 0.61 of it (a label's edge and the strokes of a row
// of print): the check for smaller boxes side by side rejected the true face. A gap between
// two boxes runs on to the face's sides; that line stops short of them.
TEST(PositionOnSimulatedCell, TheGapBetweenSmallerBoxesRunsOnToTheSides) {
  EXPECT_EQ(scenesSucceeding(5555, {371}), 1);
}

// Layers of 300x200 boxes (2026/145 and 286, 16 each) and of 400x300 boxes (182, two) whose
// faces tile 600x400 ones: without the check for smaller boxes side by side, 600x400 faces
// (S 0.65-0.98) win those layers. The gaps between the boxes run on to the faces' sides, so
// the check, which now asks that of them, still rejects them. 4242/874: two 400x300 boxes
// turned 0.4 degrees against each other, their gap a wedge that leaves the dividing line of a
// 600x400 face 12 mm off near one end (an edge along 0.47 of that end): a quarter is enough.
TEST(PositionOnSimulatedCell, AFaceMadeOfSmallerBoxesSideBySideIsRejected) {
  EXPECT_EQ(scenesSucceeding(2026, {145, 182, 286}) + scenesSucceeding(4242, {874}), 4);
}

// A box on a pallet's boards with one neighbour a gap away: its silhouette's outline lies on
// the layer boundary along 0.93 of it. From 0.9 (it was 0.95) a box counts as alone on its
// layer, and its S of 0.58 is enough.
TEST(PositionOnSimulatedCell, ABoxWithOneNeighbourAGapAwayCountsAsAlone) {
  EXPECT_EQ(scenesSucceeding(8484, {979}), 1);
}

// A label's edge in line with a row of print of the same polarity, across the whole inner
// part of the face: the seam check took it for the gap between two boxes. It stops short of
// the face's sides; a seam runs on to them.
TEST(PositionOnSimulatedCell, PrintInLineWithALabelIsNoSeam) {
  EXPECT_GE(scenesSucceeding(4242, {91}) + scenesSucceeding(303, {185}) + scenesSucceeding(9001, {881}) +
                scenesSucceeding(5151, {9, 411}),
            4);  // of 5
}

// Faces 1.8-5.5 degrees off their box's angle, their sides paired on a neighbour's straight
// edge or the line of a gap, with a side partly without edge: the caliper's turn around the
// centre measured there did not reach the face's own edges. Measured anew at trial angles
// (sides.h: remeasureTurned), they lie on their boxes.
TEST(PositionOnSimulatedCell, AFaceOffItsAngleIsMeasuredAnewAtTrialAngles) {
  EXPECT_GE(scenesSucceeding(9001, {651}) + scenesSucceeding(7373, {118, 347, 706}), 3);  // of 4
}

// Faces that a measurement anew at every face, taken when 5 % sharper, would turn 1.3-2.5
// degrees off, sharper there on print or a neighbour's edge but with a side losing its edge:
// only a face with a side partly without edge is measured anew, the new face must be 20 %
// sharper, and it keeps the support of its weakest side.
TEST(PositionOnSimulatedCell, AFaceMeasuredAnewKeepsTheSupportOfItsSides) {
  EXPECT_GE(scenesSucceeding(4242, {74, 121, 189, 324}) + scenesSucceeding(6262, {507}) + scenesSucceeding(7373, {394}),
            5);  // of 6
}

// 2828/109: a box in a layer of 300x200 boxes whose candidate lay 53 mm off it, beyond the
// 30 mm search window. The search settled 20 mm off, on a label's edge and the far flank of
// the gap beside the box (S 0.57). Its neighbours' proposals at the box were taken for
// repeats of that face; a face below min_score settles only what a candidate does, and the
// box's own face (S 0.89) replaces it. 7373/817: a true face of S 0.66, at min_score and
// above, still settles them (from 0.7 down, a proposal put a face 6 mm off at 0.68 in its
// place).
TEST(PositionOnSimulatedCell, AFaceBelowTheMinimumScoreLeavesTheProposalsBesideItOpen) {
  EXPECT_EQ(scenesSucceeding(2828, {109}) + scenesSucceeding(7373, {817}), 2);
}

// 1010/800: a box alone on a pallet's boards, brighter than it beside its long sides. The
// caliper paired a long side on the boards' texture, 14 px beyond the box. The step inside
// lies there in all four parts of the side (14.7, 14.3, 13.3 and 15.4 px in), with no line
// through all four within 1 px; a deeper step may leave one part off the line of the other
// three, and the face moves onto it.
TEST(PositionOnSimulatedCell, ADeepStepMayLeaveOnePartOffItsLine) {
  EXPECT_EQ(scenesSucceeding(1010, {800}), 1);
}

// 1010/70: a box alone on its layer, 30 mm from the point below the left camera. Its steps
// turn it by 0.66 degrees, under the turn they act on (0.7); the lines along which its sides
// leave its plane, by 1.05 degrees, the same way. The lines then decide: the face turns onto
// its box (it was 1.1 degrees off).
TEST(PositionOnSimulatedCell, TheLinesDecideWhereTheStepsTurnAFaceTooLittle) {
  EXPECT_EQ(scenesSucceeding(1010, {70}), 1);
}

// 1919/354: a box alone at a pallet's corner, one long side against a white floor marking.
// Measured with either polarity from the fine search's pose, its sides paired on the
// marking's edge, 22 px off and 1.3 degrees off its box's angle; the steps moved the face onto
// its box, and it kept that angle. Measured again from where the steps put it, it has its
// box's angle. Only a face moved further than the near search reaches is: 2026/158, a face
// moved 1.2 px onto its steps, measured again turned 1.1 degrees off its box.
TEST(PositionOnSimulatedCell, AFaceTheStepsMovedFarIsMeasuredAgainWhereItMoved) {
  EXPECT_EQ(scenesSucceeding(1919, {354}) + scenesSucceeding(2026, {158}), 2);
}

// Boxes at a pallet's edge beside something brighter than them, where S of the face's own
// polarity peaks off the box, at or above min_score, and the face measured from there fails
// (its sides are not the box's); S of either polarity peaks sharply on the box (0.97-1.00),
// and the face is measured from that peak. 2424/702: a box alone on its layer, a long side
// against a white floor marking and a large label beside it; own S peaks 0.66 38 mm off and is
// 0.33 at the box. 1313/719: a box at the pallet's edge whose far side lies against a bright
// strip; own S peaks 0.79 28 mm off along its length. 5858/18 was missed the same way.
TEST(PositionOnSimulatedCell, AFaceWhoseOwnPeakFailsIsMeasuredFromThePeakOfEitherPolarity) {
  EXPECT_EQ(scenesSucceeding(2424, {702}) + scenesSucceeding(1313, {719}) + scenesSucceeding(5858, {18}), 3);
}

// 1313/235: a box300 50 mm from the point below the left camera, turned 2.5 degrees against
// its neighbours on both long sides; the caliper followed their edges, 1.1 degrees off. Its
// steps turn it by 0.99 degrees, the lines along which its sides leave its plane by 1.43, and
// the face measured at the steps' turn is 0.12 degrees off its box; but its steps lie no
// straighter than before (beside the wedges' narrow ends they scatter by a pixel). The lines'
// agreement keeps the turn.
TEST(PositionOnSimulatedCell, TheLinesConfirmATurnByTheSteps) {
  EXPECT_EQ(scenesSucceeding(1313, {235}), 1);
}

// 4646/427: a top layer of four box600 covering the pallet. Each box has two sides on the
// layer's boundary in the range image, which reaches beyond the boxes along the baseline, and
// every box600 candidate lay 38-49 mm off its box, beyond the 30 mm search window: nothing
// was found. Searched again over a window twice as wide, all four are.
TEST(PositionOnSimulatedCell, ASceneWhereNothingWasFoundIsSearchedAgainOverAWiderWindow) {
  EXPECT_EQ(scenesSucceeding(4646, {427}), 1);
}

// 5757/155: a box400 beside a neighbour a gap away, its far long side against pallet boards
// brighter than it. S of its own polarity peaks at 0.49, under min_score; S of either polarity
// peaks at 0.98 on the box, where its own polarity has 0.33, under what a face not alone on its
// layer needs there (0.35). Its outline lies on the layer's boundary along 71 % of it: it is
// measured from that peak as a face alone would be.
TEST(PositionOnSimulatedCell, AFaceOutlinedInTheRangeImageIsMeasuredFromThePeakOfEitherPolarity) {
  EXPECT_EQ(scenesSucceeding(5757, {155}), 1);
}

// A side whose parts' steps lie 6-9 px inside it but scatter by 2-3 px, too much to agree
// within a pixel: 5151/38, a box300 whose face had taken the gap beside it and a line of print
// inside it for its long sides, 17 mm off its box; 1919/654, a box300 at a pallet's edge
// measured 5.3 mm off along its length, with the steps of one short side 5.6-7.9 px inside it.
// The face moves onto the median of the parts.
TEST(PositionOnSimulatedCell, ASideWhoseStepsScatterWellInsideItIsOffItsBox) {
  EXPECT_EQ(scenesSucceeding(5151, {38}) + scenesSucceeding(1919, {654}), 2);
}

// 9292/292: a box300 at a pallet's corner, measured 0.04 degrees off its box; the steps of its
// two short sides drift the same way along them (by 1.1 degrees), its long sides have too few
// parts with a step, and turned by the short sides the face was 1.1 degrees off, where one long
// side's steps drift by 1 degree. A turn by the two short sides alone is not kept where a long
// side shows the turned face turned. Box300 faces below the camera that their short sides turn
// onto their boxes keep the turn: 2026/21 (2.8 degrees off before it; a long side's steps lie
// straight after it), 6868/674 (1.1 degrees off; its long sides have no parts with a step).
TEST(PositionOnSimulatedCell, ATurnByTheShortSidesAloneIsNotKeptWhereALongSideShowsItTurned) {
  EXPECT_EQ(scenesSucceeding(9292, {292}) + scenesSucceeding(2026, {21}) + scenesSucceeding(6868, {674}), 3);
}

// 1313/84: a box300 at a pallet's corner, a gap away from its neighbours (alone in the range
// image), one long side against a white floor marking that runs slanted to it; measured 2.5
// degrees off its box, on the marking's far edge and a weak edge inside the face. The steps of
// three sides drift by 2.3-3.1 degrees, each side's parts up to 1.2 px off a straight line
// (more than one side's turn may have); the three together turn the face onto its box.
TEST(PositionOnSimulatedCell, ThreeSidesWhoseStepsAgreeLooselyTurnAFarTurnedFace) {
  EXPECT_EQ(scenesSucceeding(1313, {84}), 1);
}

// 9292/615: a box300 at a pallet's edge whose top has a row of text in line with a label's
// edge, 38 mm from its side against a neighbour and 162 mm from its side on the layer's edge,
// which is on its step: the box on that side of the line would be narrower than any model's
// face, so the line is print, not a seam.
TEST(PositionOnSimulatedCell, PrintNarrowerThanAnyFaceFromAStepIsNoSeam) {
  EXPECT_EQ(scenesSucceeding(9292, {615}), 1);
}

// 8181/157: a box300 below the left camera, turned 2.3 degrees against its neighbours; the
// caliper measured it 0.3 degrees off its box, and its steps showed it straight (0.28 degrees).
// Measured anew (remeasureTurned) it turned 2 degrees onto its neighbours' edges, where both
// its short sides' steps drift by 2.3 degrees: it keeps the first measurement.
TEST(PositionOnSimulatedCell, AFaceMeasuredAnewMustNotLieLessStraightOnItsSteps) {
  EXPECT_EQ(scenesSucceeding(8181, {157}), 1);
}

// Scenes that failed before the changes that made them succeed, one or more per change: the
// rotation window that grows past its end (605, 627, 765), the longer turn scan (383), the
// lower similarity and either polarity for a box alone on its layer (164, 955, 304; 3 of seed
// 303), the seam of one polarity (71) and the extraction's slack for a blob alone (33).
TEST(PositionOnSimulatedCell, ScenesThatOnceFailedSucceed) {
  EXPECT_GE(scenesSucceeding(2026, {33, 71, 164, 304, 383, 605, 627, 765, 955}) + scenesSucceeding(303, {3}), 9);  // of 10
}

}  // namespace
}  // namespace pv
