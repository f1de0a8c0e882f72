// The ceiling marker of a point (server/API.md, the point's `ceiling`): what the points table
// shows when the point's runs touched the ceiling while being judged.
export function ceilingMarkOf(ceiling) {
  if (!ceiling || typeof ceiling !== 'object') return null;
  if (ceiling.flag === 'near_F_ex')
    return { text: '⚠ ceiling', cls: 'ceiling-mark strong', title: ceiling.note || "runs near F_ex touched the ceiling: not the model's F_ex" };
  if (ceiling.flag === 'stray')
    return { text: 'ceiling (stray)', cls: 'ceiling-mark', title: ceiling.note || 'stray particles near F_ex touched the ceiling' };
  if (ceiling.flag === 'touched')
    return { text: 'ceiling', cls: 'ceiling-mark', title: ceiling.note || 'some runs touched the ceiling, none near F_ex' };
  return null;
}
