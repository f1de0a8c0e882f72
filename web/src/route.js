// The page's address: which view a hash names, and the hash a study view writes for its
// chosen point and runs. Pure functions of strings, so the router and the views agree.

// '#/study/3?point=5' -> { parts: ['study', '3'], query: URLSearchParams('point=5') }.
export function parseHash(hash) {
  const raw = String(hash || '').replace(/^#\/?/, '');
  const [path, query = ''] = raw.split('?');
  const parts = path.split('/').filter(Boolean);
  return { parts, query: new URLSearchParams(query) };
}

// The hash study `id`'s view should show for `query`, or null when the address already names
// another view. A study view's fetch can resolve after the user (or a link) has changed the
// hash but before the router has seen the change; writing its own hash then would take the
// page back to the study it is leaving.
export function studyHash(currentHash, id, query) {
  const { parts } = parseHash(currentHash);
  if (parts[0] !== 'study' || parts[1] !== String(id)) return null;
  const q = query.toString();
  return `#/study/${id}${q ? `?${q}` : ''}`;
}
