// Entry point: every <script type="application/json" class="pm-data" data-for=ID> on the page
// mounts a viewer or a label page into the element ID (viz/viewer.h and viz/label_page.h write them).
import { mountLabeler } from './label.js';
import { injectStyle } from './ui.js';
import { mountViewer } from './viewer.js';

function mountAll() {
  injectStyle();
  const mounted = [];
  for (const script of document.querySelectorAll('script.pm-data')) {
    const root = document.getElementById(script.dataset.for);
    if (!root || root.pm) continue;
    try {
      const data = JSON.parse(script.textContent);
      mounted.push(data.kind === 'label' ? mountLabeler(root, data) : mountViewer(root, data));
    } catch (e) {
      root.textContent = `pointmaml: this view could not be shown: ${e.message}`;
      root.className = 'pm-error';
      console.error(e);
    }
  }
  window.pointmaml = { widgets: mounted, ready: true };
}

if (document.readyState === 'loading') document.addEventListener('DOMContentLoaded', mountAll);
else mountAll();
