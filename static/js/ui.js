// The page's frame: element lookup, the error banner, the busy indicator, the tabs.

export const $ = (id) => document.getElementById(id);

export function showError(msg) {
  $('error-text').textContent = msg;
  $('error').hidden = false;
}
export function clearError() {
  $('error').hidden = true;
  $('error-text').textContent = '';
}
/** An API error as the page shows it: `Code: message`. */
export const errorText = (e) => (e.code ? e.code + ': ' : '') + e.message;

// A count, as requests overlap.
let busyCount = 0;
export function busy(on) {
  busyCount += on ? 1 : -1;
  $('busy').hidden = busyCount <= 0;
}

/** Wires the error banner and the tabs; `onView(id)` runs after a tab shows view `id`. */
export function initUi(onView) {
  $('error-close').addEventListener('click', clearError);
  const tabs = document.querySelectorAll('.tab');
  for (const tab of tabs) {
    tab.addEventListener('click', () => {
      for (const t of tabs) {
        t.classList.toggle('active', t === tab);
        t.setAttribute('aria-selected', t === tab ? 'true' : 'false');
        $(t.dataset.view).hidden = t !== tab;
      }
      onView(tab.dataset.view);
    });
  }
}
